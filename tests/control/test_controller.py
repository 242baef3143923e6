"""Algorithm 2 (SPEC §5): low-pass forward speed from p_coll, yaw rate from steering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mulvprl.control import Controller, ControllerParams
from mulvprl.errors import MulvprlError


def test_speed_is_low_pass_of_collision_free_speed() -> None:
    controller = Controller(ControllerParams(alpha=0.2, v_max=0.2, stop_threshold=None))
    first = controller(0.0, 0.25)
    assert first.forward_speed == pytest.approx(0.2 * 0.75 * 0.2)
    second = controller(0.0, 0.25)
    assert second.forward_speed == pytest.approx(0.8 * 0.03 + 0.2 * 0.75 * 0.2)
    for _ in range(200):
        last = controller(0.0, 0.25)
    assert last.forward_speed == pytest.approx(0.75 * 0.2)


def test_yaw_rate_is_clipped_steering_times_s_max_positive_left() -> None:
    controller = Controller(ControllerParams(s_max_deg=40.0))
    assert controller(0.5, 0.0).yaw_rate == pytest.approx(math.radians(20.0))
    assert controller(-3.0, 0.0).yaw_rate == pytest.approx(-math.radians(40.0))
    assert controller(7.0, 0.0).yaw_rate == pytest.approx(math.radians(40.0))


def test_high_collision_probability_brings_the_drone_to_a_halt() -> None:
    controller = Controller(ControllerParams(alpha=0.2, v_max=0.3, stop_threshold=0.5))
    for _ in range(50):
        cruising = controller(0.0, 0.0)
    assert cruising.forward_speed == pytest.approx(0.3, rel=1e-4)
    stopping = controller(0.0, 0.6)
    assert stopping.forward_speed == pytest.approx(0.8 * cruising.forward_speed)
    for _ in range(100):
        stopped = controller(0.0, 0.6)
    assert stopped.forward_speed < 1e-9
    plain = Controller(ControllerParams(alpha=1.0, v_max=0.3, stop_threshold=None))
    assert plain(0.0, 0.6).forward_speed == pytest.approx(0.4 * 0.3)


def test_a_collision_probability_of_exactly_the_threshold_stops() -> None:
    """p ≥ 0.5 is a predicted collision everywhere (SPEC §3, evaluation)."""
    below = float(np.nextafter(np.float32(0.5), np.float32(0)))
    for p_coll, target in ((0.5, 0.0), (below, (1 - below) * 0.3)):
        controller = Controller(ControllerParams(alpha=1.0, v_max=0.3, stop_threshold=0.5))
        assert controller(0.0, p_coll).forward_speed == pytest.approx(target)


def test_reset_starts_at_rest() -> None:
    controller = Controller()
    controller(0.0, 0.0)
    controller.reset()
    assert controller.speed == 0.0


def test_invalid_alpha_is_a_user_error() -> None:
    with pytest.raises(MulvprlError, match="alpha"):
        ControllerParams(alpha=0.0)
