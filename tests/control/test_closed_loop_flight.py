"""Closed-loop flights in the named worlds: the references' bounds and the outcome rules."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mulvprl.control import (
    Controller,
    ControllerParams,
    ExpertReference,
    FlightLimits,
    PolicyPilot,
    Prediction,
    StraightReference,
    Window,
    fly,
    policy_from_trained,
)
from mulvprl.errors import MulvprlError
from mulvprl.sim import Camera, named_world

FAST = ControllerParams(v_max=0.5)  # the same law, faster, so that tests fly in about a second
CAMERA = Camera(16, 12)  # references do not look; keep rendering cheap


class Constant:
    """A pilot that always predicts the same thing."""

    def __init__(self, steer: float, coll_prob: float) -> None:
        self.prediction = Prediction(steer, coll_prob)
        self.frames: list[np.ndarray] = []

    def reset(self) -> None:
        self.frames.clear()

    def __call__(self, frame: np.ndarray, pose) -> Prediction:
        self.frames.append(frame)
        return self.prediction


def test_expert_reaches_the_end_of_corridor2() -> None:
    world = named_world("corridor2")
    record = fly(world, ExpertReference(world), Controller(FAST), CAMERA, seed=0)
    assert record.outcome == "reached_end"
    assert record.progress_m >= world.length - FlightLimits().goal_zone_m
    assert record.path_length_m > 0.9 * world.length
    assert record.min_clearance_m > 0.3
    assert record.mean_speed == pytest.approx(0.5, rel=0.05)


def test_straight_collides_before_the_first_bend_of_corridor1() -> None:
    world = named_world("corridor1")
    record = fly(world, StraightReference(), Controller(FAST), CAMERA, seed=0)
    assert record.outcome == "collision"
    assert 15.0 < record.path_length_m < 30.0
    assert record.min_clearance_m < 0.1


def test_flights_are_deterministic_per_seed() -> None:
    world = named_world("office")
    limits = FlightLimits(max_time_s=5.0)
    a = fly(world, StraightReference(), Controller(FAST), CAMERA, seed=3, limits=limits)
    b = fly(world, StraightReference(), Controller(FAST), CAMERA, seed=3, limits=limits)
    c = fly(world, StraightReference(), Controller(FAST), CAMERA, seed=4, limits=limits)
    assert np.array_equal(a.poses, b.poses)
    assert not np.array_equal(a.poses, c.poses)


@pytest.mark.parametrize(
    ("coll_prob", "params"),
    [(1.0, ControllerParams()), (0.9, ControllerParams(stop_threshold=0.5))],
    ids=["certain-collision", "stop-rule"],
)
def test_halting_in_front_of_nothing_is_trapped(coll_prob: float, params) -> None:
    world = named_world("corridor1")
    pilot = Constant(0.0, coll_prob)  # always "about to collide": the controller never moves
    record = fly(world, pilot, Controller(params), CAMERA, limits=FlightLimits(trap_time_s=3.0))
    assert record.outcome == "trapped"
    assert record.time_s == pytest.approx(3.0)
    assert record.path_length_m < 0.025  # process noise only
    assert len(pilot.frames) == 30 and pilot.frames[0].shape == (12, 16)


def test_a_controller_at_another_rate_is_refused() -> None:
    """Its gain is matched to its dt, so a 5 Hz controller would not be the script's law here."""
    world = named_world("corridor1")
    with pytest.raises(MulvprlError, match=r"dt=0\.2"):
        fly(world, StraightReference(), Controller(dt=0.2), CAMERA)


def test_circling_without_progress_is_trapped() -> None:
    world = named_world("office")
    pilot = Constant(1.0, 0.0)  # full left turn at 0.2 m/s: a 0.29 m circle
    record = fly(world, pilot, Controller(), CAMERA, limits=FlightLimits(trap_time_s=6.0))
    assert record.outcome == "trapped"
    assert record.path_length_m > 0.6


def test_timeout_while_still_progressing() -> None:
    world = named_world("corridor1")
    record = fly(world, StraightReference(), Controller(), CAMERA, limits=FlightLimits(4.0))
    assert record.outcome == "timeout"
    assert record.time_s == pytest.approx(4.0)
    per_step = record.steps
    assert set(per_step) >= {"steer", "coll_prob", "v_cmd_mps", "yaw_rate_cmd_rps"}
    assert len(per_step["v_cmd_mps"]) == 40
    assert np.all(np.diff(per_step["v_cmd_mps"]) > 0)  # the low-pass ramps up from rest


class WindowRecorder(torch.nn.Module):
    """A 'trained' module that keeps every window it is shown (it cannot stream, so the policy
    hands it the buffered frames themselves)."""

    def __init__(self) -> None:
        super().__init__()
        self.windows: list[torch.Tensor] = []

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        self.windows.append(frames.clone())
        zero = frames.new_zeros(frames.shape[0])
        return {"steer": zero, "coll": zero - 5.0}


def test_a_policy_trained_at_step_2_flies_with_frames_0_2_s_apart() -> None:
    """The run config's data.step = 2 frames of the 10 Hz recording: in flight, at the same camera
    rate, the window [t−6, t−4, t−2, t] holds frames 0.2 s apart, as the script's 5 Hz frames."""
    data = {"width": 16, "height": 12, "crop": None, "history": 3, "step": 2}
    module = WindowRecorder()
    policy = policy_from_trained(module, data)
    seen: list[np.ndarray] = []

    class Watching(PolicyPilot):
        def __call__(self, frame: np.ndarray, pose) -> Prediction:
            seen.append(frame)
            return super().__call__(frame, pose)

    limits = FlightLimits(max_time_s=1.5)
    record = fly(named_world("corridor1"), Watching(policy), Controller(), CAMERA, limits=limits)
    windows = module.windows[-len(seen) :]  # those of the flight (not the policy's probes)
    assert len(seen) == 15 and record.dt == pytest.approx(0.1)
    assert Window(policy.history, policy.step_size).describe(record.dt) == {
        "history": 3,
        "step": 2,
        "frames": 4,
        "frame_period_s": pytest.approx(0.1),
        "frames_apart_s": pytest.approx(0.2),
        "span_s": pytest.approx(0.6),
    }
    frames = torch.from_numpy(np.stack(seen)).float() / 255.0
    for t in range(6, 15):
        window = windows[t][0, :, 0]  # (T, H, W), oldest first
        expected = frames[[t - 6, t - 4, t - 2, t]]  # 0.6, 0.4, 0.2 and 0 s before the command
        assert torch.equal(window, expected)
    assert not torch.equal(frames[13], frames[14])  # consecutive frames do differ
