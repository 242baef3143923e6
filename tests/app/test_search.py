"""Hyperparameter search: `mulvprl-train` returns `optimized_metric` to an Optuna sweeper."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest
from omegaconf import OmegaConf
from shared import train_command

from mulvprl import training
from mulvprl.errors import MulvprlError


@pytest.mark.slow  # about 35 s: two trials in subprocesses
def test_optuna_search_of_two_trials_stores_its_study(tiny_sim_root: Path, tmp_path: Path) -> None:
    optuna = pytest.importorskip("optuna")
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    args = ("data.batch_size=8", "debug=smoke", "hparams_search=mulvprl_sim")
    command = train_command(
        tmp_path, tiny_sim_root, *args, "hydra.sweeper.n_trials=2", multirun=True
    )
    env = {**os.environ, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1"}
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]

    outputs = tmp_path / "outputs"
    done = sorted((outputs / "runs" / "mulvprl" / "sim").glob("*/head/done.json"))
    assert len(done) == 2  # one run directory per trial
    stored = sorted(json.loads(p.read_text())["validation"]["val/loss"] for p in done)
    database = outputs / "searches" / "mulvprl_sim.db"
    study = optuna.load_study(study_name="mulvprl_sim", storage=f"sqlite:///{database}")
    assert [t.state.name for t in study.trials] == ["COMPLETE", "COMPLETE"]
    assert sorted(t.value for t in study.trials) == stored
    assert len({t.params["hparams.sim.temperature"] for t in study.trials}) == 2
    best = OmegaConf.load(outputs / "runs" / "optimization_results.yaml")
    assert best.best_value == stored[0]


def _last_logged(csv_path: Path, key: str) -> float:
    rows = list(csv.DictReader(csv_path.open()))
    return float([row[key] for row in rows if row.get(key)][-1])


def test_trained_resumed_and_finished_runs_return_the_last_validation_value(
    compose_train, tmp_path: Path
) -> None:
    cfg = compose_train("debug=smoke", "optimized_metric=val/steer_rmse")
    run_dir = tmp_path / "run"
    training.train_stages(cfg, run_dir)
    value = training.optimized_value(cfg, run_dir)
    logged = _last_logged(run_dir / "head" / "csv" / "metrics.csv", "val/steer_rmse")
    assert value == pytest.approx(logged, rel=1e-6) and value > 0
    assert training.train_stages(cfg, run_dir) and training.optimized_value(cfg, run_dir) == value
    # Killed after the final stage's last checkpoint: the resumed fit validates nothing more, and
    # the value comes back from the checkpoint.
    (run_dir / "head" / "done.json").unlink()
    (run_dir / "metrics.json").unlink()
    training.train_stages(cfg, run_dir)
    assert training.optimized_value(cfg, run_dir) == value


def test_unknown_optimized_metric_lists_the_stored_ones(compose_train, tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    training.train_stages(compose_train("debug=smoke"), run_dir)
    assert training.optimized_value(compose_train("debug=smoke"), run_dir) is None
    with pytest.raises(MulvprlError, match=r"optimized_metric=val/nope: .*val/loss"):
        training.optimized_value(compose_train("debug=smoke", "optimized_metric=val/nope"), run_dir)
