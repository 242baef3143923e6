"""Algorithm 2 (SPEC §5): low-pass forward speed from p_coll, yaw rate from steering, matched in
time to the authors' flight script (α = 0.2 per 0.2 s step, no stop rule)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mulvprl.control import Controller, ControllerParams
from mulvprl.errors import MulvprlError
from mulvprl.sim import CAMERA_RATE_HZ


def script_speeds(coll_probs: np.ndarray, alpha=0.2, v_max=0.2) -> np.ndarray:
    """MulVPRL_UAV_control.py's law, one value per inference step (0.2 s at its 5 Hz)."""
    v, out = 0.0, []
    for p in coll_probs:
        v = (1 - alpha) * v + alpha * (1 - p) * v_max
        out.append(v)
    return np.array(out)


def test_defaults_are_the_authors_script() -> None:
    params = ControllerParams()
    assert (params.alpha, params.alpha_period_s, params.v_max, params.s_max_deg) == (
        0.2,
        0.2,
        0.2,
        40.0,
    )
    assert params.stop_threshold is None  # the script declares beta = 0.5 and never uses it
    controller = Controller()
    assert controller.dt == pytest.approx(1.0 / CAMERA_RATE_HZ)
    assert controller.alpha == pytest.approx(1 - 0.8**0.5)  # ≈ 0.1056 per 0.1 s
    assert controller.alpha == pytest.approx(0.105572809, abs=1e-9)


def test_alpha_step_of_one_period_is_alpha() -> None:
    for alpha, period in ((0.2, 0.2), (0.5, 0.1), (1.0, 0.3)):
        params = ControllerParams(alpha=alpha, alpha_period_s=period)
        assert params.alpha_step(period) == pytest.approx(alpha, rel=1e-12)
        assert Controller(params, dt=period).alpha == pytest.approx(alpha, rel=1e-12)
    assert ControllerParams(alpha=1.0).alpha_step(0.05) == 1.0  # no low-pass at any rate


def test_10hz_step_response_equals_the_scripts_5hz_every_0_2_s() -> None:
    """A step from rest, and any p_coll held for the script's 0.2 s: the same speeds at every
    0.2 s, however the step is divided (10 Hz here; 20 Hz too)."""
    rng = np.random.default_rng(0)
    for probs in (np.zeros(40), np.full(40, 0.3), rng.uniform(0, 1, 40)):
        script = script_speeds(probs)
        for rate, per in ((10.0, 2), (20.0, 4)):
            controller = Controller(dt=1.0 / rate)
            ours = np.array([controller(0.0, p).forward_speed for p in np.repeat(probs, per)])
            np.testing.assert_allclose(ours[per - 1 :: per], script, rtol=1e-12, atol=1e-15)
    assert script_speeds(np.zeros(40))[-1] == pytest.approx(0.2, rel=1e-3)


def test_speed_is_low_pass_of_collision_free_speed() -> None:
    controller = Controller(ControllerParams(alpha=0.2, v_max=0.2), dt=0.2)
    first = controller(0.0, 0.25)
    assert first.forward_speed == pytest.approx(0.2 * 0.75 * 0.2)
    second = controller(0.0, 0.25)
    assert second.forward_speed == pytest.approx(0.8 * 0.03 + 0.2 * 0.75 * 0.2)
    for _ in range(200):
        last = controller(0.0, 0.25)
    assert last.forward_speed == pytest.approx(0.75 * 0.2)


def test_without_the_stop_rule_speed_only_tends_to_zero_as_p_coll_tends_to_one() -> None:
    for p_coll in (0.5, 0.9, 0.99, 1.0):
        controller = Controller()
        for _ in range(300):
            command = controller(0.0, p_coll)
        assert command.forward_speed == pytest.approx((1 - p_coll) * 0.2, abs=1e-12)


def test_yaw_rate_is_clipped_steering_times_s_max_positive_left() -> None:
    controller = Controller(ControllerParams(s_max_deg=40.0))
    assert controller(0.5, 0.0).yaw_rate == pytest.approx(math.radians(20.0))
    assert controller(-3.0, 0.0).yaw_rate == pytest.approx(-math.radians(40.0))
    assert controller(7.0, 0.0).yaw_rate == pytest.approx(math.radians(40.0))


def test_the_stop_rule_when_set_brings_the_drone_to_a_halt() -> None:
    controller = Controller(ControllerParams(alpha=0.2, v_max=0.3, stop_threshold=0.5), dt=0.1)
    for _ in range(100):
        cruising = controller(0.0, 0.0)
    assert cruising.forward_speed == pytest.approx(0.3, rel=1e-4)
    stopping = controller(0.0, 0.6)
    assert stopping.forward_speed == pytest.approx(math.sqrt(0.8) * cruising.forward_speed)
    for _ in range(200):
        stopped = controller(0.0, 0.6)
    assert stopped.forward_speed < 1e-9
    plain = Controller(ControllerParams(alpha=1.0, v_max=0.3))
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


def test_invalid_parameters_are_user_errors() -> None:
    with pytest.raises(MulvprlError, match="alpha"):
        ControllerParams(alpha=0.0)
    with pytest.raises(MulvprlError, match="alpha_period_s"):
        ControllerParams(alpha_period_s=0.0)
    with pytest.raises(MulvprlError, match="dt"):
        Controller(dt=0.0)
