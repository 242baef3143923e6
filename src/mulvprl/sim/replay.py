"""The geometry behind a recorded frame: its distance ahead at the pose meta.json stores, in the
world rebuilt (the named worlds for testing, `dataset_worlds` of the recording's options for the
procedural splits).

Offline checks that label frames by the simulator's own rules read it here, e.g. the collision
head's false alarms on the steering flights' free views (`mulvprl.metrics.FreeSpaceAlarms`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from mulvprl.errors import MulvprlError
from mulvprl.sim.flights import distance_ahead
from mulvprl.sim.options import RECORDING_FILE, RecorderOptions
from mulvprl.sim.recorder import dataset_worlds
from mulvprl.sim.world import World
from mulvprl.sim.worlds import NAMED_WORLDS, named_world
from mulvprl.tasks import TESTING

META_FILE = "meta.json"
# A rebuilt world is the recorded one when its collision flights' stored distances come back:
# all but 1 % of their frames within 1 cm (a pose rounded to 1e-6 m can move a ray past an edge).
MATCH_TOLERANCE_M = 0.01
MATCH_OUTLIERS = 0.01


class ReplayError(MulvprlError):
    """A simulator recording whose frames cannot be placed in their worlds (names the file)."""


def split_worlds(split: str, options: RecorderOptions | None) -> dict[str, World] | None:
    """The worlds a recording of `split` flies, by name; None for a procedural split without the
    recording's options (its worlds cannot be drawn again)."""
    if split == TESTING:
        return {name: named_world(name) for name in NAMED_WORLDS}
    if options is None:
        return None
    worlds = dataset_worlds(options.scale, options.seed, options)[split]
    return {world.name: world for world in worlds}


def recorded_distance_ahead(
    folders: Sequence[Path], frames: Sequence[int], worlds: Mapping[str, World] | None
) -> list[np.ndarray] | None:
    """Per experiment folder, the distance ahead (m) of each of its `frames[i]` frames at the
    recorded pose: one `distance_ahead` call per experiment. None when no folder has the
    recorder's meta.json (HDIN's own meta.json has no world or pose). Collision experiments store
    the distance the recorder measured; a world whose flights do not reproduce it is not the
    recorded one (ReplayError). `worlds` None: `split_worlds` could not draw them (ReplayError)."""
    paths = [Path(folder) / META_FILE for folder in folders]
    metas = [_recorder_meta(path) for path in paths]
    if all(meta is None for meta in metas):
        return None
    if worlds is None:
        raise ReplayError(
            f"{Path(folders[0]).parent}: procedural worlds, drawn again only from the "
            f"recording's options ({RECORDING_FILE}, or the datamodule's simulate), which are "
            "not given"
        )
    ahead, errors = [], {}
    for path, meta, n in zip(paths, metas, frames, strict=True):
        if meta is None:
            raise ReplayError(
                f"{path}: no world and pose (expected the recorder's meta.json, as the split's "
                "other experiments have)"
            )
        name = meta["world"]
        if name not in worlds:
            raise ReplayError(
                f"{path}: world {name!r} cannot be rebuilt (expected one of {', '.join(worlds)})"
            )
        poses = np.asarray(meta["pose"], dtype=np.float64)
        if poses.shape != (n, 3):
            raise ReplayError(f"{path}: pose has shape {list(poses.shape)}, expected [{n}, 3]")
        distance = distance_ahead(worlds[name], poses)
        if "distance_ahead" in meta:
            recorded = np.asarray(meta["distance_ahead"], dtype=np.float64)
            if recorded.shape == distance.shape:
                errors.setdefault(name, []).append(np.abs(distance - recorded))
        ahead.append(distance)
    for name, error in errors.items():
        off = float(np.mean(np.concatenate(error) > MATCH_TOLERANCE_M))
        if off > MATCH_OUTLIERS:
            raise ReplayError(
                f"{Path(folders[0]).parent}: world {name!r} rebuilt is not the recorded one "
                f"({off:.0%} of its collision frames' distance_ahead differ by more than "
                f"{MATCH_TOLERANCE_M} m; was it recorded by another version of the simulator?)"
            )
    return ahead


def _recorder_meta(path: Path) -> dict | None:
    """The recorder's meta.json of an experiment (world and per-frame pose), or None."""
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(meta, dict) or "world" not in meta or "pose" not in meta:
        return None
    return meta
