"""Seeded, epoch-dependent batches mixing steering and collision samples (resumable)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from mulvprl.errors import MulvprlError
from mulvprl.tasks import COLL, STEER


class SeededBatchSampler:
    """Batches of sample indices whose order is a pure function of (seed, epoch).

    By default the tasks mix at random, as in DroNet. With `steer_fraction` f every batch holds
    exactly round(f·B) steering samples; an epoch then lasts until the pool that needs the most
    batches has been seen once (each sample of it exactly once), while the other pool cycles
    through fresh permutations. `drop_last=False` rounds that count up instead (random mixing:
    the last batch is short).

    With `num_replicas` processes (DDP) the order is that of one process with batch size
    `num_replicas · batch_size`, and each rank takes its slice of every batch: gathering the
    ranks' embeddings gives exactly the single-process batch.

    Lightning calls `set_epoch` on `batch_sampler.sampler`, so this object is its own `sampler`.
    Set `start_batch` to skip that many batches in the next iteration only (mid-epoch resume);
    `len()` stays the full epoch length, as the trainer's batch counter expects.
    """

    def __init__(
        self,
        task_of_sample: np.ndarray,
        batch_size: int,
        seed: int,
        shuffle: bool = True,
        drop_last: bool = True,
        steer_fraction: float | None = None,
        num_replicas: int = 1,
        rank: int = 0,
    ) -> None:
        if batch_size < 1:
            raise MulvprlError(f"batch_size={batch_size}: expected >= 1")
        if not 0 <= rank < num_replicas:
            raise MulvprlError(f"rank={rank}: expected 0 <= rank < num_replicas={num_replicas}")
        self.tasks = np.asarray(task_of_sample)
        self.local_batch_size, self.num_replicas, self.rank = batch_size, num_replicas, rank
        batch_size *= num_replicas  # planned as one global batch, sliced per rank
        self.batch_size, self.seed = batch_size, seed
        self.shuffle, self.drop_last = shuffle, drop_last
        self.steer_fraction = steer_fraction
        self.epoch = 0
        self.start_batch = 0
        if steer_fraction is not None:
            if not 0.0 <= steer_fraction <= 1.0:
                raise MulvprlError(f"steer_fraction={steer_fraction}: expected a value in [0, 1]")
            n_steer = round(steer_fraction * batch_size)
            self._quota = {STEER: n_steer, COLL: batch_size - n_steer}
            self._pools = {task: np.flatnonzero(self.tasks == task) for task in self._quota}
            for task, quota in self._quota.items():
                if quota and not self._pools[task].size:
                    name = "steering" if task == STEER else "collision"
                    raise MulvprlError(
                        f"steer_fraction={steer_fraction}: batches need {quota} {name} samples "
                        "but the split has none"
                    )

    @property
    def sampler(self) -> SeededBatchSampler:
        return self

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        rounding = np.floor if self.drop_last else np.ceil
        if self.steer_fraction is None:
            return int(rounding(len(self.tasks) / self.batch_size))
        return int(max(rounding(len(self._pools[t]) / q) for t, q in self._quota.items() if q))

    def __iter__(self) -> Iterator[list[int]]:
        # A generator on purpose: torch's worker iterator calls iter() twice before drawing, so
        # the epoch and start_batch are read (and start_batch reset) at the first batch drawn.
        skip, self.start_batch = self.start_batch, 0
        rng = np.random.default_rng([self.seed, self.epoch])
        batches = self._mixed(rng) if self.steer_fraction is None else self._fixed(rng)
        start = self.rank * self.local_batch_size
        for batch in batches[skip:]:
            yield batch[start : start + self.local_batch_size]

    def _mixed(self, rng: np.random.Generator) -> list[list[int]]:
        order = rng.permutation(len(self.tasks)) if self.shuffle else np.arange(len(self.tasks))
        size = self.batch_size
        return [order[i * size : (i + 1) * size].tolist() for i in range(len(self))]

    def _fixed(self, rng: np.random.Generator) -> list[list[int]]:
        n = len(self)
        parts = []
        for task, quota in self._quota.items():
            if quota:
                pool = self._pools[task]
                cycles = -(-n * quota // len(pool))
                stream = np.tile(pool, (cycles, 1))
                if self.shuffle:
                    stream = rng.permuted(stream, axis=1)
                parts.append(stream.ravel()[: n * quota].reshape(n, quota))
        batches = np.concatenate(parts, axis=1)
        if self.shuffle:
            batches = rng.permuted(batches, axis=1)
        return batches.tolist()
