"""Closed-loop validation during training: the callback's scores, what it leaves untouched, and
stage II's checkpoint monitored on them."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from mulvprl import training
from mulvprl.control import FlightRecord
from mulvprl.errors import MulvprlError
from mulvprl.lightning_modules.flight_validation import (
    PROGRESS,
    SUCCESS,
    FlightValidation,
    fly_module,
    score_flights,
)
from mulvprl.sim import named_world

sys.path.insert(0, str(Path(__file__).parents[1] / "control"))
from tiny_systems import SIZE, mulvprl_stage

TINY_DATA = {"width": SIZE[1], "height": SIZE[0], "crop": None, "history": 3, "step": 2}
FLIGHTS = (
    "flight_validation.enabled=true",
    "flight_validation.scale=tiny",
    "flight_validation.seed=0",
    "flight_validation.worlds=1",
    "flight_validation.time_limit_s=2",
)


def record(progress_m: float, length_m: float = 20.0) -> FlightRecord:
    return FlightRecord("w", "timeout", 0.1, np.zeros((2, 3)), {}, progress_m, length_m)


def test_success_is_the_goal_zone_and_progress_the_share_of_the_centreline() -> None:
    scores = score_flights([record(18.0), record(17.9), record(5.0), record(25.0)])
    assert scores.success == pytest.approx(2 / 4)  # 18.0 and 25.0 lie within 2 m of the end
    assert scores.progress == pytest.approx((0.9 + 0.895 + 0.25 + 1.0) / 4)
    with pytest.raises(MulvprlError, match="no flights"):
        score_flights([])


def test_the_callback_leaves_modes_and_rng_as_they_were() -> None:
    stage = mulvprl_stage().train()  # the frozen backbone stays in eval mode
    modes = {name: m.training for name, m in stage.named_modules()}
    assert not all(modes.values())
    callback = FlightValidation([named_world("deadend")], TINY_DATA, time_limit_s=1.0)
    torch.manual_seed(5)
    rng = torch.get_rng_state()
    scores = callback.fly(stage)
    assert torch.equal(torch.get_rng_state(), rng)
    assert {name: m.training for name, m in stage.named_modules()} == modes
    assert 0.0 <= scores.success <= 1.0 and 0.0 <= scores.progress <= 1.0
    # deterministic: the same weights fly the same flight
    again = fly_module(stage, TINY_DATA, [named_world("deadend")], 1.0)
    assert np.array_equal(again.flights[0].poses, scores.flights[0].poses)


def test_flight_validation_logs_both_keys_and_monitors_stage_two(
    compose_train, tmp_path: Path
) -> None:
    cfg = compose_train("debug=smoke", *FLIGHTS)
    run_dir = tmp_path / "run"
    training.train_stages(cfg, run_dir)
    with open(run_dir / "head" / "csv" / "metrics.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get(PROGRESS)]
    assert len(rows) == 1  # one epoch: one validation
    for key in (SUCCESS, PROGRESS):
        assert 0.0 <= float(rows[0][key]) <= 1.0
    done = json.loads((run_dir / "head" / "done.json").read_text())
    assert set(done["validation"]) >= {SUCCESS, PROGRESS}
    best = torch.load(run_dir / "head" / "best.ckpt", weights_only=False)
    states = [v for k, v in best["callbacks"].items() if k.startswith("BestCheckpoint")]
    assert states and states[0]["monitor"] == PROGRESS
    assert "'mode': 'max'" in next(k for k in best["callbacks"] if k.startswith("BestCheckpoint"))
    # stage I has no policy: it neither flies nor monitors flights
    with open(run_dir / "contrastive" / "csv" / "metrics.csv", newline="") as f:
        assert PROGRESS not in (csv.DictReader(f).fieldnames or [])


def test_monitor_false_keeps_the_stage_monitor(compose_train, tmp_path: Path) -> None:
    cfg = compose_train("debug=smoke", *FLIGHTS, "flight_validation.monitor=false")
    training.train_stages(cfg, tmp_path / "run")
    best = torch.load(tmp_path / "run" / "head" / "best.ckpt", weights_only=False)
    states = [v for k, v in best["callbacks"].items() if k.startswith("BestCheckpoint")]
    assert states[0]["monitor"] == "val/loss"


def flight_validation(cfg):
    options = training.FlightValidationOptions(**cfg.flight_validation)
    return training.sim_data.flight_validation(options, cfg.data, int(cfg.seed))


def test_worlds_need_a_scale_or_names(compose_train, tmp_path: Path) -> None:
    # data.simulate=null and a dataset without recording.json: nothing says which worlds
    cfg = compose_train("flight_validation.enabled=true", f"data.root={tmp_path}")
    with pytest.raises(MulvprlError, match=r"flight_validation\.scale/seed"):
        flight_validation(cfg)
    # the tiny dataset's recording.json does
    recorded = compose_train("flight_validation.enabled=true")
    assert [w.name for w in flight_validation(recorded).worlds] == ["validation00-corridor"]
    named = compose_train("flight_validation.enabled=true", "flight_validation.worlds=[deadend]")
    assert [w.name for w in flight_validation(named).worlds] == ["deadend"]
    tiny = compose_train(*FLIGHTS, "flight_validation.worlds=5")  # the split has 1
    assert [w.name for w in flight_validation(tiny).worlds] == ["validation00-corridor"]
