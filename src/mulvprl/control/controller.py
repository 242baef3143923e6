"""The paper's Algorithm 2: (steering, collision probability) → (forward speed, yaw rate)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mulvprl.errors import MulvprlError


@dataclass(frozen=True)
class Command:
    """What a drone driver executes: forward speed (m/s, ≥ 0) and yaw rate (rad/s, + = left)."""

    forward_speed: float
    yaw_rate: float


@dataclass(frozen=True)
class ControllerParams:
    """Algorithm 2's constants (SPEC §5); `v_max` is 0.3 m/s in the paper's Corridor 2.

    `stop_threshold`: at p_coll ≥ this (p = 0.5 included, the rule that counts a predicted
    collision everywhere) the speed target is 0, so the low-pass brings the drone to a halt in
    front of an obstacle; None keeps the plain law of Algorithm 2. The stop is ours: the
    authors' flight script declares `beta = 0.5` but never uses it (SPEC §5).
    """

    alpha: float = 0.2
    v_max: float = 0.2
    s_max_deg: float = 40.0
    stop_threshold: float | None = 0.5

    def __post_init__(self) -> None:
        if not 0.0 < self.alpha <= 1.0:
            raise MulvprlError(f"controller.alpha={self.alpha}: expected 0 < alpha <= 1")
        if self.v_max < 0.0 or self.s_max_deg < 0.0:
            raise MulvprlError(
                f"controller.v_max={self.v_max}, s_max_deg={self.s_max_deg}: expected >= 0"
            )

    @property
    def s_max(self) -> float:
        """Maximum yaw rate in rad/s."""
        return math.radians(self.s_max_deg)


class Controller:
    """v_t = (1−α)·v_{t−1} + α·(1 − p_coll)·V_max and θ_t = clip(steer, −1, 1)·S_max.

    Stateful (the low-pass speed); `reset()` before a new flight. Positive steering turns left.
    """

    def __init__(self, params: ControllerParams | None = None) -> None:
        self.params = params or ControllerParams()
        self.speed = 0.0

    def reset(self) -> None:
        """Start at rest, as the drone does after take-off."""
        self.speed = 0.0

    def __call__(self, steer: float, coll_prob: float) -> Command:
        p = self.params
        coll_prob = min(max(float(coll_prob), 0.0), 1.0)
        stop = p.stop_threshold is not None and coll_prob >= p.stop_threshold
        target = 0.0 if stop else (1.0 - coll_prob) * p.v_max
        self.speed = (1.0 - p.alpha) * self.speed + p.alpha * target
        yaw_rate = min(max(float(steer), -1.0), 1.0) * p.s_max
        return Command(forward_speed=self.speed, yaw_rate=yaw_rate)
