"""Epoch schedules of the losses: the collision weight β (SPEC §2), DroNet's hard-mining k (§3)."""

import math
from dataclasses import dataclass

from mulvprl.errors import MulvprlError


def beta_schedule(epoch: int | float, decay: float, epoch0: float) -> float:
    """β(epoch) = max(0, 1 − exp(−decay·(epoch − epoch0))): collision term fades in after epoch0."""
    return max(0.0, 1.0 - math.exp(-decay * (epoch - epoch0)))


@dataclass(frozen=True)
class BetaSchedule:
    """β schedule as a config object: `BetaSchedule(decay=1/3, epoch0=3)(epoch)` (HDIN)."""

    decay: float
    epoch0: float

    def __post_init__(self) -> None:
        if not self.decay >= 0:
            raise MulvprlError(f"beta schedule decay: expected a number >= 0, got {self.decay}")

    def __call__(self, epoch: int | float) -> float:
        """β at `epoch` (0-based, as Keras and Lightning count)."""
        return beta_schedule(epoch, self.decay, self.epoch0)


def hard_mining_k(epoch: int | float, batch_size: int, floor: int) -> int:
    """DroNet's k set at the end of `epoch`: the whole batch until epoch 30, then shrinking towards
    `floor` (10 MSE, 5 BCE). Rounded half to even like DroNet's `np.round`. The loss sums the
    min(k, n) largest of a task's n per-sample losses and divides by k.
    """
    shrink = max(0.0, 1.0 - math.exp(-(epoch - 30) / 30))
    return round(batch_size - (batch_size - floor) * shrink)


@dataclass(frozen=True)
class HardMining:
    """DroNet's hard mining as a config object: each MulSL term keeps only its k largest
    per-sample losses, k from `hard_mining_k` with a floor per term. The one place that decides
    k; `mulvprl.losses.supervised` reduces with it."""

    mse_floor: int = 10
    bce_floor: int = 5

    def __post_init__(self) -> None:
        for name in ("mse_floor", "bce_floor"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value > 0):
                raise MulvprlError(f"hard mining {name}: expected a positive integer, got {value}")

    def k(self, epoch: int | float, batch_size: int) -> tuple[int, int]:
        """(k of the MSE term, k of the BCE term) used in training epoch `epoch` (0-based) for a
        batch of this size. DroNet starts at k = B and updates k at the end of each epoch
        (`MyCallback.on_epoch_end`), so epoch E trains with the k of epoch E − 1."""
        previous = epoch - 1  # epoch 0: -1, which gives k = B like DroNet's initial value
        return (
            hard_mining_k(previous, batch_size, self.mse_floor),
            hard_mining_k(previous, batch_size, self.bce_floor),
        )
