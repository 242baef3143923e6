"""The paper's Algorithm 2: (steering, collision probability) → (forward speed, yaw rate)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mulvprl.errors import MulvprlError
from mulvprl.sim import CAMERA_RATE_HZ


@dataclass(frozen=True)
class Command:
    """What a drone driver executes: forward speed (m/s, ≥ 0) and yaw rate (rad/s, + = left)."""

    forward_speed: float
    yaw_rate: float


@dataclass(frozen=True)
class ControllerParams:
    """Algorithm 2's constants (SPEC §5) as the authors' flight script flies them; `v_max` is
    0.3 m/s in the paper's Corridor 2.

    `alpha` is the low-pass gain per `alpha_period_s`: the script applies α = 0.2 once per
    inference step, about 0.2 s at its 5 Hz. A controller stepping every dt applies
    `alpha_step(dt)`, which keeps the script's time constant at any control rate.

    `stop_threshold`: None (default) is the script's plain law, whose speed only tends to 0 as
    p_coll → 1. A number is our option: at p_coll ≥ it (p = 0.5 included, the rule that counts a
    predicted collision everywhere) the speed target is 0, so the low-pass brings the drone to a
    halt in front of an obstacle (the script declares `beta = 0.5` but never uses it).
    """

    alpha: float = 0.2
    alpha_period_s: float = 0.2
    v_max: float = 0.2
    s_max_deg: float = 40.0
    stop_threshold: float | None = None

    def __post_init__(self) -> None:
        if not 0.0 < self.alpha <= 1.0:
            raise MulvprlError(f"controller.alpha={self.alpha}: expected 0 < alpha <= 1")
        if not self.alpha_period_s > 0.0:
            raise MulvprlError(
                f"controller.alpha_period_s={self.alpha_period_s}: expected a period > 0 s"
            )
        if self.v_max < 0.0 or self.s_max_deg < 0.0:
            raise MulvprlError(
                f"controller.v_max={self.v_max}, s_max_deg={self.s_max_deg}: expected >= 0"
            )

    @property
    def s_max(self) -> float:
        """Maximum yaw rate in rad/s."""
        return math.radians(self.s_max_deg)

    def alpha_step(self, dt: float) -> float:
        """The gain per control step of dt seconds with the time constant of α per period:
        1 − (1 − α)^(dt / period), so that dt/period steps decay as one step of α does."""
        return 1.0 - (1.0 - self.alpha) ** (dt / self.alpha_period_s)


class Controller:
    """v_k = (1−a)·v_{k−1} + a·target with target (1 − p_coll)·V_max, a = α matched to the step
    dt, and θ_k = clip(steer, −1, 1)·S_max.

    Stateful (the low-pass speed); `reset()` before a new flight. Positive steering turns left.
    `dt` is the time between calls: the simulator's and the paper's camera period by default.
    """

    def __init__(self, params: ControllerParams | None = None, dt: float | None = None) -> None:
        self.params = params or ControllerParams()
        self.dt = 1.0 / CAMERA_RATE_HZ if dt is None else float(dt)
        if not self.dt > 0.0:
            raise MulvprlError(f"controller dt={dt}: expected a control period > 0 s")
        self.alpha = self.params.alpha_step(self.dt)
        self.speed = 0.0

    def reset(self) -> None:
        """Start at rest, as the drone does after take-off."""
        self.speed = 0.0

    def __call__(self, steer: float, coll_prob: float) -> Command:
        p = self.params
        coll_prob = min(max(float(coll_prob), 0.0), 1.0)
        stop = p.stop_threshold is not None and coll_prob >= p.stop_threshold
        target = 0.0 if stop else (1.0 - coll_prob) * p.v_max
        self.speed = (1.0 - self.alpha) * self.speed + self.alpha * target
        yaw_rate = min(max(float(steer), -1.0), 1.0) * p.s_max
        return Command(forward_speed=self.speed, yaw_rate=yaw_rate)
