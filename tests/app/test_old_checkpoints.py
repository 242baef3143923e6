"""Checkpoints written before the stage and loader refactor still load, predict as they did, and
fly (tests/fixtures/old_checkpoints/README.md)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from mulvprl.checkpoints import load_policy, load_trained
from mulvprl.control import Controller, ControllerParams, FlightLimits, PolicyPilot, fly
from mulvprl.sim import CAMERA_RATE_HZ, Camera, named_world

FIXTURES = Path(__file__).parent.parent / "fixtures" / "old_checkpoints"
MULVPRL = FIXTURES / "mulvprl_head.ckpt"
DEEPEXPLORER = FIXTURES / "deepexplorer_mulvprl_train.ckpt"
# The outputs of these checkpoints at commit 116f83d on two fixed random windows.
EXPECTED = {
    MULVPRL: {"steer": [-0.029866, 0.098373], "coll": [-0.815969, -0.811598]},
    DEEPEXPLORER: {"steer": [-0.137367, -0.130251]},
}


@pytest.mark.parametrize("path", list(EXPECTED), ids=lambda p: p.stem)
def test_old_checkpoint_predicts_as_before(path: Path) -> None:
    trained = load_trained(path)
    frames = torch.rand(2, 4, 1, 24, 32, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        out = trained.module(frames)
    assert sorted(out) == sorted(EXPECTED[path])
    for task, values in EXPECTED[path].items():
        torch.testing.assert_close(out[task], torch.tensor(values), atol=1e-4, rtol=0)


@pytest.mark.parametrize("path", list(EXPECTED), ids=lambda p: p.stem)
def test_old_checkpoint_flies(path: Path) -> None:
    coll = MULVPRL if path == DEEPEXPLORER else None
    loaded = load_policy(path, coll)
    camera = Camera(width=32, height=24, noise_std=2.0)
    controller = Controller(ControllerParams(), dt=1.0 / CAMERA_RATE_HZ)
    record = fly(
        named_world("corridor1"),
        PolicyPilot(loaded.policy),
        controller,
        camera,
        0,
        FlightLimits(max_time_s=5.0),
        True,
    )
    # At 116f83d both flew 0.53 m in the 5 s (timeout), a collision-free start down the corridor.
    assert record.outcome == "timeout"
    assert record.path_length_m == pytest.approx(0.53, abs=0.02)
