from pathlib import Path

import numpy as np
import pytest
import torch
from layout_fixtures import STEER_A, frame_id

from mulvprl.datamodules import (
    Preprocess,
    SequenceDataset,
    open_frame_cache,
    read_split,
)
from mulvprl.errors import DatasetError
from mulvprl.tasks import COLL, STEER

# Training trajectories: collision001 (10 frames, ids 0-9), steer001 (12, ids 10-21),
# steer002 (8, ids 22-29).
OFFSETS = {0: 0, 1: 10, 2: 22}


@pytest.fixture
def split(dataset_root: Path, tmp_path: Path):
    trajectories = read_split(dataset_root, "training")
    cache = open_frame_cache(trajectories, Preprocess(32, 24), tmp_path / "c", dataset_root)
    return cache, trajectories


def _ids(frames: torch.Tensor) -> list[int]:
    return [frame_id(f[0].numpy()) for f in frames]


def test_skip_windows_stay_inside_their_trajectory(split) -> None:
    ds = SequenceDataset(*split, history=3, step=2, future=True, start="skip")
    # t from kn = 6 to L-1-n: 10 -> 6..7, 12 -> 6..9, 8 -> none.
    assert len(ds) == 2 + 4
    np.testing.assert_array_equal(ds.experiment, [0, 0, 1, 1, 1, 1])
    np.testing.assert_array_equal(ds.index, [6, 7, 6, 7, 8, 9])
    for i in range(len(ds)):
        sample = ds[i]
        e, t = int(sample["experiment"]), int(sample["index"])
        assert _ids(sample["frames"]) == [OFFSETS[e] + t + d for d in (-6, -4, -2, 0)]
        assert frame_id(sample["future"][0].numpy()) == OFFSETS[e] + t + 2
    assert ds[2]["label"].item() == pytest.approx(STEER_A[6])


def test_pad_repeats_the_first_frame(split) -> None:
    ds = SequenceDataset(*split, history=3, step=2, future=True, start="pad")
    assert len(ds) == 8 + 10 + 6  # t from 0 to L-1-n
    first = ds[int(np.flatnonzero((ds.experiment == 1) & (ds.index == 3))[0])]
    assert _ids(first["frames"]) == [10, 10, 11, 13]


def test_without_future_every_frame_is_a_sample(split) -> None:
    ds = SequenceDataset(*split, history=1, step=1, future=False, start="pad")
    assert len(ds) == 30
    assert "future" not in ds[0]
    assert ds[len(ds) - 1]["index"].item() == 7  # the last frame of steer002 is kept


def test_sample_fields_follow_the_batch_contract(split) -> None:
    ds = SequenceDataset(*split, history=3, step=2)
    sample = ds[0]
    assert sample["frames"].shape == (4, 1, 24, 32)
    assert sample["frames"].dtype == torch.uint8
    assert sample["future"].shape == (1, 24, 32)
    assert sample["label"].dtype == torch.float32
    assert sample["task"].dtype == torch.int64
    assert sample["experiment"].dtype == torch.int64
    assert sample["index"].dtype == torch.int64
    assert sample["mirrored"].dtype == torch.bool
    np.testing.assert_array_equal(ds.task_of_sample, [COLL, COLL, STEER, STEER, STEER, STEER])


def test_batched_fetch_equals_single_samples(split) -> None:
    ds = SequenceDataset(*split, history=2, step=1, mirror=True)
    indices = [5, 0, len(ds) - 1, len(ds) // 2 + 3]
    batch = ds.__getitems__(indices)
    for row, i in enumerate(indices):
        for key, value in ds[i].items():
            torch.testing.assert_close(batch[key][row], value)


def test_mirroring_flips_negates_steering_and_doubles(split) -> None:
    plain = SequenceDataset(*split, history=3, step=2, mirror=False)
    ds = SequenceDataset(*split, history=3, step=2, mirror=True)
    assert len(ds) == 2 * len(plain)
    n = len(plain)
    np.testing.assert_array_equal(ds.mirrored, [False] * n + [True] * n)
    for i in range(n):
        original, mirrored = ds[i], ds[n + i]
        torch.testing.assert_close(mirrored["frames"], original["frames"].flip(-1))
        torch.testing.assert_close(mirrored["future"], original["future"].flip(-1))
        assert mirrored["index"] == original["index"]
        sign = -1.0 if original["task"] == STEER else 1.0
        assert mirrored["label"].item() == pytest.approx(sign * original["label"].item())
    # The fixture's black stripe is on the left; mirrored, it is on the right.
    assert ds[n]["frames"][0, 0, :, -1].max() == 0
    assert ds[0]["frames"][0, 0, :, 0].max() == 0


def test_no_sample_fits(split) -> None:
    with pytest.raises(DatasetError, match=r"no trajectory is long enough for windows"):
        SequenceDataset(*split, history=10, step=2)


def test_cache_of_other_trajectories_is_refused(split) -> None:
    cache, trajectories = split
    with pytest.raises(DatasetError, match=r"frame cache does not match the trajectories"):
        SequenceDataset(cache, trajectories[:2])
