import numpy as np
import pytest

from mulvprl.datamodules import SeededBatchSampler
from mulvprl.errors import MulvprlError
from mulvprl.tasks import COLL, STEER

# 70 steering and 30 collision samples, interleaved.
TASKS = np.where(np.arange(100) % 10 < 7, STEER, COLL)


def _epoch(sampler: SeededBatchSampler, epoch: int = 0) -> list[list[int]]:
    sampler.set_epoch(epoch)
    return list(sampler)


def test_random_mixing_covers_every_sample_once_with_both_tasks_in_batches() -> None:
    sampler = SeededBatchSampler(TASKS, batch_size=16, seed=0, drop_last=False)
    batches = _epoch(sampler)
    assert len(batches) == len(sampler) == 7
    assert sorted(i for b in batches for i in b) == list(range(100))
    mixed = [set(TASKS[b]) == {STEER, COLL} for b in batches]
    assert all(mixed)
    assert len({tuple(TASKS[b]) for b in batches}) > 1  # the ratio varies: random mixing


def test_drop_last_drops_the_short_batch() -> None:
    sampler = SeededBatchSampler(TASKS, batch_size=16, seed=0, drop_last=True)
    batches = _epoch(sampler)
    assert len(batches) == len(sampler) == 6
    assert all(len(b) == 16 for b in batches)
    assert len(set(i for b in batches for i in b)) == 96


def test_fixed_ratio_is_exact_in_every_batch() -> None:
    sampler = SeededBatchSampler(TASKS, batch_size=10, seed=3, steer_fraction=0.5)
    batches = _epoch(sampler)
    # Steering needs 70/5 = 14 batches, collision 30/5 = 6: the epoch is 14 batches long and
    # every steering sample is seen once, collision cycles.
    assert len(batches) == len(sampler) == 14
    assert all((TASKS[b] == STEER).sum() == 5 for b in batches)
    steer = [i for b in batches for i in b if TASKS[i] == STEER]
    assert sorted(steer) == list(np.flatnonzero(TASKS == STEER))
    coll = [i for b in batches for i in b if TASKS[i] == COLL]
    assert set(coll) == set(np.flatnonzero(TASKS == COLL))
    assert all(len(set(b)) == len(b) for b in batches)


def test_fixed_ratio_rounds_the_steering_count() -> None:
    sampler = SeededBatchSampler(TASKS, batch_size=48, seed=0, steer_fraction=0.3)
    assert all((TASKS[b] == STEER).sum() == round(0.3 * 48) for b in _epoch(sampler))


def test_order_is_a_function_of_seed_and_epoch() -> None:
    make = lambda seed: SeededBatchSampler(TASKS, batch_size=8, seed=seed)  # noqa: E731
    assert _epoch(make(1), 2) == _epoch(make(1), 2)
    assert _epoch(make(1), 2) != _epoch(make(1), 3)
    assert _epoch(make(1), 2) != _epoch(make(2), 2)
    sampler = make(1)
    assert list(sampler) == list(sampler)  # iterating does not advance any hidden state


def test_lightning_reaches_set_epoch_through_sampler() -> None:
    sampler = SeededBatchSampler(TASKS, batch_size=8, seed=0)
    sampler.sampler.set_epoch(4)
    assert sampler.epoch == 4


@pytest.mark.parametrize("fraction", [None, 0.25])
def test_start_batch_resumes_exactly_the_remaining_batches(fraction) -> None:
    sampler = SeededBatchSampler(TASKS, batch_size=8, seed=5, steer_fraction=fraction)
    full = _epoch(sampler, 1)
    sampler.start_batch = 4
    assert _epoch(sampler, 1) == full[4:]
    assert sampler.start_batch == 0
    assert _epoch(sampler, 1) == full  # only the next iteration skips
    assert len(sampler) == len(full)


def test_unshuffled_is_in_order() -> None:
    sampler = SeededBatchSampler(TASKS, batch_size=30, seed=0, shuffle=False, drop_last=False)
    assert _epoch(sampler) == [list(range(i, min(i + 30, 100))) for i in range(0, 100, 30)]


def test_fixed_ratio_needs_both_tasks() -> None:
    with pytest.raises(MulvprlError, match=r"steer_fraction=0.5: batches need 4 collision"):
        SeededBatchSampler(np.zeros(10, np.int64), batch_size=8, seed=0, steer_fraction=0.5)


def test_ranks_split_the_single_process_batches_exactly() -> None:
    tasks = np.array([0, 1] * 25)
    single = list(SeededBatchSampler(tasks, 8, seed=5))
    ranks = [list(SeededBatchSampler(tasks, 4, seed=5, num_replicas=2, rank=r)) for r in (0, 1)]
    assert len(ranks[0]) == len(ranks[1]) == len(single)
    for whole, first, second in zip(single, *ranks, strict=True):
        assert first + second == whole
