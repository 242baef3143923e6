"""The real-drone boundary: frames in, (forward speed, yaw rate) commands out.

A driver (Crazyflie + AI-deck, a ground robot, ...) implements `DroneDriver`; the policy code
never sees it. Sign conventions (SPEC §5): forward speed in m/s along the camera axis, ≥ 0; yaw
rate in rad/s, positive = counter-clockwise seen from above = turn left. Frames are greyscale
uint8 (H, W) (or BGR (H, W, 3)) at any size: the policy resizes and crops them as its training
data were. `read()` should block until the next frame, so the camera paces the loop (the
paper's 10 Hz); the controller's `dt` must be that period (`Controller(params, dt=1 / rate)`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from mulvprl.control.controller import Command, Controller
from mulvprl.control.streaming import Policy, Prediction

STOP = Command(forward_speed=0.0, yaw_rate=0.0)


class DroneDriver(Protocol):
    """What a drone or robot provides; no drone library is needed anywhere else."""

    def read(self) -> np.ndarray | None:
        """The next camera frame, or None when the stream ended (landing, lost link)."""
        ...

    def send(self, command: Command) -> None:
        """Execute a velocity command until the next one."""
        ...

    def stop(self) -> None:
        """Hover / halt: called once at the end of every run, also after an error."""
        ...


StepHook = Callable[[int, Prediction, Command], bool | None]


def run_drone(
    driver: DroneDriver,
    policy: Policy,
    controller: Controller | None = None,
    max_steps: int | None = None,
    on_step: StepHook | None = None,
) -> int:
    """Fly until the frames end, `max_steps`, or `on_step` returns True; returns steps flown.

    The driver is always told to stop at the end, also on Ctrl-C or an exception.
    """
    controller = controller or Controller()
    policy.reset()
    controller.reset()
    steps = 0
    try:
        while max_steps is None or steps < max_steps:
            frame = driver.read()
            if frame is None:
                break
            prediction = policy(frame)
            coll = 0.0 if prediction.coll_prob is None else prediction.coll_prob
            command = controller(prediction.steer, coll)
            driver.send(command)
            steps += 1
            if on_step is not None and on_step(steps, prediction, command):
                break
    finally:
        driver.send(STOP)
        driver.stop()
    return steps
