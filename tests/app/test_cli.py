"""The installed command line: multirun sweeps, loggers, and one-line user errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from shared import train_command


def run_cli(
    tmp_path: Path, root: Path, *args: str, multirun: bool = False
) -> subprocess.CompletedProcess:
    command = train_command(tmp_path, root, "data.batch_size=8", *args, multirun=multirun)
    env = {**os.environ, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1"}
    return subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)


def test_multirun_sweep_writes_one_run_per_job(tiny_sim_root: Path, tmp_path: Path) -> None:
    result = run_cli(tmp_path, tiny_sim_root, "debug=smoke", "seed=1,2", multirun=True)
    assert result.returncode == 0, result.stderr[-2000:]
    runs = list((tmp_path / "outputs" / "runs" / "mulvprl" / "sim").glob("*/metrics.json"))
    assert len(runs) == 2
    assert sorted(json.loads(p.read_text())["seed"] for p in runs) == [1, 2]


def test_user_experiment_on_the_search_path_gets_its_own_run(
    tiny_sim_root: Path, tmp_path: Path
) -> None:
    """A file of one's own that inherits a built-in experiment and sets no `system`."""
    user = tmp_path / "my_conf"
    (user / "experiment").mkdir(parents=True)
    (user / "experiment" / "mine.yaml").write_text(
        "# @package _global_\ndefaults:\n  - mulvprl_no_cls_mlp\n"
    )
    search = f"hydra.searchpath=[file://{user}]"
    # Every test batch: the first two hold collision frames only.
    every_batch = "trainer.limit_test_batches=null"
    result = run_cli(tmp_path, tiny_sim_root, "debug=smoke", every_batch, search, "experiment=mine")
    assert result.returncode == 0, result.stderr[-2000:]
    runs = tmp_path / "outputs" / "runs"
    assert [p.name for p in runs.iterdir()] == ["mine"]
    (metrics_path,) = (runs / "mine" / "sim").glob("*/metrics.json")
    metrics = json.loads(metrics_path.read_text())
    assert metrics["system"] == "mine"
    assert "test/steer_rmse" in metrics and "test/coll_acc" not in metrics  # inherited heads


def test_user_error_is_one_line_and_exit_status_one(tmp_path: Path) -> None:
    result = run_cli(tmp_path, tmp_path / "no-such-dataset", "debug=smoke")
    assert result.returncode == 1
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: ") and "no-such-dataset" in last


def test_unknown_experiment_lists_the_choices(tiny_sim_root: Path, tmp_path: Path) -> None:
    result = run_cli(tmp_path, tiny_sim_root, "experiment=nope")
    assert result.returncode != 0
    assert "mulvprl" in result.stderr and "nope" in result.stderr


@pytest.mark.slow
def test_wandb_offline_run_keeps_its_id_on_resume(tiny_sim_root: Path, tmp_path: Path) -> None:
    first = run_cli(tmp_path, tiny_sim_root, "debug=smoke", "logger=many")
    assert first.returncode == 0, first.stderr[-2000:]
    (run_dir,) = (tmp_path / "outputs" / "runs" / "mulvprl" / "sim").iterdir()
    ids = {s: (run_dir / s / "wandb_id").read_text() for s in ("contrastive", "head")}
    assert ids["contrastive"] != ids["head"]
    # Stage II crashed: rerunning resumes it and logs into the same W&B run.
    (run_dir / "head" / "done.json").unlink()
    (run_dir / "metrics.json").unlink()
    second = run_cli(tmp_path, tiny_sim_root, "debug=smoke", "logger=many")
    assert second.returncode == 0, second.stderr[-2000:]
    assert (run_dir / "head" / "wandb_id").read_text() == ids["head"]
    offline_runs = list((run_dir / "wandb").glob(f"offline-run-*-{ids['head']}"))
    assert len(offline_runs) == 2
    assert (run_dir / "head" / "tensorboard").is_dir()


def test_misspelt_config_key_is_named(tiny_sim_root: Path, tmp_path: Path) -> None:
    result = run_cli(tmp_path, tiny_sim_root, "trainer.max_epoch=3")
    assert result.returncode != 0
    assert "trainer.max_epoch" in result.stderr


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        # Hydra's hint would be "use +trainer.max_epoch=3", and that reaches the Trainer.
        (
            ["trainer.max_epoch=3"],
            "trainer.max_epoch: not an argument of Trainer (did you mean trainer.max_epochs?)",
        ),
        (
            ["+trainer.max_epoch=3"],
            "trainer.max_epoch: not an argument of Trainer (did you mean trainer.max_epochs?)",
        ),
        (["seed=abc"], "seed='abc': expected an integer >= 0"),
        (["data.batch_size=abc"], "data.batch_size='abc': expected an integer >= 1"),
        (["data.batch_size=2.5"], "data.batch_size=2.5: expected an integer >= 1"),
        # not "backbone checkpoint not found": no epoch was trained, so stage I has no checkpoint
        (
            ["trainer.max_epochs=0"],
            "trainer.max_epochs=0: stage contrastive would train no epoch and leave no checkpoint "
            "(expected >= 1, or -1 with trainer.max_steps >= 1)",
        ),
    ],
)
def test_config_mistakes_are_one_line_naming_the_key(
    tiny_sim_root: Path, tmp_path: Path, args: list[str], expected: str
) -> None:
    result = run_cli(tmp_path, tiny_sim_root, "debug=smoke", *args)
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1] == f"error: {expected}"
    assert not (tmp_path / "outputs" / "runs").exists()  # and no run folder left behind


def test_a_missing_data_root_is_one_line(tmp_path: Path) -> None:
    command = [
        sys.executable,
        "-m",
        "mulvprl.apps.train",
        f"paths.output_dir={tmp_path / 'outputs'}",
        "data=hdin",
        "trainer.accelerator=cpu",
        "debug=smoke",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last == "error: data.root: no value given (expected data.root=... on the command line)"
    assert not (tmp_path / "outputs" / "runs").exists()
