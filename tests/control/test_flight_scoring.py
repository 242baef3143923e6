"""How flights are scored: the goal zone of arrival worlds, and exploration flights' time limit,
trapped time and coverage."""

from __future__ import annotations

import numpy as np
import pytest

from mulvprl.control import (
    EXPLORATION,
    Controller,
    ControllerParams,
    ExpertReference,
    FlightLimits,
    Prediction,
    StraightReference,
    coverage_m2,
    fly,
    trapped_steps,
)
from mulvprl.errors import MulvprlError
from mulvprl.sim import BODY_RADIUS, Camera, ExpertPilot, distance_ahead, named_world

FAST = ControllerParams(v_max=0.5)
CAMERA = Camera(16, 12)


class StopsBeforeWalls:
    """The expert's steering, with p_coll = 1 once a wall lies `stop_m` ahead: a policy whose
    collision head fires early, as a trained one does before the 1.0 m label."""

    def __init__(self, world, stop_m: float) -> None:
        self.world, self.stop_m, self.expert = world, stop_m, ExpertPilot(world)

    def reset(self) -> None:
        """Stateless."""

    def __call__(self, frame: np.ndarray, pose) -> Prediction:
        ahead = float(distance_ahead(self.world, pose.as_array(), BODY_RADIUS))
        return Prediction(self.expert.steering(pose), float(ahead < self.stop_m))


class Constant:
    def __init__(self, steer: float, coll_prob: float) -> None:
        self.prediction = Prediction(steer, coll_prob)

    def reset(self) -> None:
        """Stateless."""

    def __call__(self, frame: np.ndarray, pose) -> Prediction:
        return self.prediction


def test_a_stop_in_front_of_the_end_wall_has_arrived() -> None:
    world = named_world("deadend")  # straight to its end wall, 1.0 m beyond the centreline
    # p_coll = 1 from 2.3 m before the wall; the script's low-pass (α 0.2 per 0.2 s) coasts
    # about 0.4 m at 0.5 m/s, so it halts about 0.7 m short of the centreline's end
    pilot = StopsBeforeWalls(world, stop_m=2.3)
    old_rule = FlightLimits(goal_zone_m=0.5, trap_time_s=3.0)  # the world's end_margin
    halted = fly(world, pilot, Controller(FAST), CAMERA, limits=old_rule)
    assert halted.outcome == "trapped"
    assert world.length - 1.0 < halted.progress_m < world.length - 0.5
    arrived = fly(world, pilot, Controller(FAST), CAMERA)
    assert arrived.outcome == "reached_end"
    assert arrived.progress_m >= world.length - FlightLimits().goal_zone_m
    assert arrived.progress_fraction == 1.0  # all the way to the goal zone
    assert halted.progress_fraction == pytest.approx(halted.progress_m / (world.length - 0.5))
    assert arrived.summary()["collisions"] == 0 and arrived.success


def test_the_goal_zone_starts_goal_zone_m_before_the_end() -> None:
    world = named_world("corridor2")
    record = fly(world, ExpertReference(world), Controller(FAST), CAMERA)
    assert record.outcome == "reached_end"
    assert world.length - 2.0 <= record.progress_m < world.length - 1.9  # ends on entering it


def test_exploration_flies_its_time_limit_and_explores() -> None:
    world = named_world("office")
    limits = FlightLimits(exploration_time_s=12.0)
    record = fly(
        world,
        ExpertReference(world),
        Controller(FAST),
        CAMERA,
        limits=limits,
        scoring=EXPLORATION,
        stop_at_end=False,
    )
    assert record.outcome == "explored" and record.success
    assert record.time_s == pytest.approx(12.0)
    assert record.trapped_time_s == 0.0
    # about 5 m of the loop at 0.5 m/s: 0.5 m cells along it, more than a strip of 10 cells
    assert 2.5 < record.coverage_m2 < 8.0
    summary = record.summary()
    assert summary["scoring"] == "exploration" and summary["collisions"] == 0
    assert summary["collision_free_time_s"] == pytest.approx(12.0)


def test_exploration_ends_at_a_collision_or_at_the_end_of_a_goal_centreline() -> None:
    world = named_world("office")
    straight = fly(world, StraightReference(), Controller(FAST), CAMERA, scoring=EXPLORATION)
    assert straight.outcome == "collision" and not straight.success
    assert straight.summary()["collisions"] == 1
    assert straight.time_s < FlightLimits().exploration_time_s
    limits = FlightLimits(exploration_time_s=60.0)
    expert = fly(
        world, ExpertReference(world), Controller(FAST), CAMERA, limits=limits, scoring=EXPLORATION
    )
    assert expert.outcome == "reached_end" and expert.time_s < 60.0


def test_halting_or_spinning_on_the_spot_is_trapped_time() -> None:
    world = named_world("office")
    limits = FlightLimits(exploration_time_s=10.0, trap_window_s=2.0)
    for pilot in (Constant(0.0, 0.9), Constant(1.0, 0.9)):  # halted; turning on the spot
        record = fly(world, pilot, Controller(), CAMERA, limits=limits, scoring=EXPLORATION)
        assert record.outcome == "trapped"
        # every step from 2.0 s (the first full window) to 10.0 s: 81 of the 100
        assert record.trapped_time_s == pytest.approx(8.1)


def test_trapped_steps_and_coverage_by_hand() -> None:
    xy = np.array([[0.0, 0.0], [0.3, 0.0], [0.6, 0.0], [0.7, 0.0], [0.75, 0.0], [0.8, 0.0]])
    # window 2: |xy[t] - xy[t-2]| for t = 2..5 is 0.6, 0.4, 0.15, 0.1
    assert trapped_steps(xy, 2, 0.5) == 3
    assert trapped_steps(xy, 6, 0.5) == 0  # no full window yet
    line = np.stack([np.linspace(0.1, 2.4, 50), np.full(50, 0.1)], axis=1)
    assert coverage_m2(line) == pytest.approx(5 * 0.25)  # cells x = 0..4
    assert coverage_m2(line, cell=1.0) == pytest.approx(3.0)
    assert coverage_m2(np.zeros((0, 2))) == 0.0


def test_bad_limits_and_scorings_name_the_key() -> None:
    with pytest.raises(MulvprlError, match="goal_zone_m"):
        FlightLimits(goal_zone_m=-1.0)
    with pytest.raises(MulvprlError, match="max_trapped_share"):
        FlightLimits(max_trapped_share=1.5)
    world = named_world("office")
    with pytest.raises(MulvprlError, match="scoring='survey'"):
        fly(world, StraightReference(), Controller(), CAMERA, scoring="survey")
    with pytest.raises(MulvprlError, match="stop_at_end=False"):
        fly(world, StraightReference(), Controller(), CAMERA, stop_at_end=False)
