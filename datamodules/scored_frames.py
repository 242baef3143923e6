"""Which frames a system is scored on: counts per task and a fingerprint of the frame set.

Two systems' test numbers compare only when they are computed over the same frames (SPEC §3,
evaluation). The fingerprint lets a comparison check that: sha1 of the sorted
(experiment path, frame index, task, label) list, the same for any system on the same data.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np

from mulvprl.tasks import COLL, STEER, TASK_NAMES


def frames_record(
    experiments: Sequence[str], index: np.ndarray, task: np.ndarray, label: np.ndarray
) -> dict[str, int | str]:
    """{"frames_steer", "frames_coll", "frames_hash"} of the samples given, one entry each.

    `experiments` holds each sample's experiment path relative to the dataset root
    (`testing/steer001`), so that the fingerprint does not depend on where the dataset lies.
    """
    task = np.asarray(task)
    rows = sorted(
        f"{e}\t{int(i)}\t{TASK_NAMES[int(t)]}\t{np.float32(y)!s}"
        for e, i, t, y in zip(experiments, index, task, label, strict=True)
    )
    digest = hashlib.sha1("\n".join(rows).encode()).hexdigest()
    return {
        "frames_steer": int((task == STEER).sum()),
        "frames_coll": int((task == COLL).sum()),
        "frames_hash": digest,
    }
