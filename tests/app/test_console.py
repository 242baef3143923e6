"""What mulvprl-train shows and keeps: stage names, one summary per stage, no third-party notices,
phase timings, the commands that come next, and the whole log in train.log (issue 15 point 10)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from shared import train_command

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONWARNINGS": "default"}


@pytest.fixture(scope="module")
def tiny_run(tiny_sim_root: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    tmp = tmp_path_factory.mktemp("console")
    command = train_command(
        Path("."),  # outputs/ below the working directory, as a user's first run
        tiny_sim_root,
        "data.batch_size=8",
        "trainer.max_epochs=1",
        "trainer.limit_train_batches=2",
        "trainer.limit_val_batches=1",
        "trainer.limit_test_batches=1",
        "trainer.enable_model_summary=true",
        "report=true",
    )
    result = subprocess.run(command, cwd=tmp, env=ENV, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]
    (run_dir,) = (tmp / "outputs" / "runs" / "mulvprl" / "sim").iterdir()
    return {"cwd": tmp, "out": result.stdout + result.stderr, "run_dir": run_dir}


def test_lightning_notices_are_gone_and_device_lines_print_once(tiny_run: dict) -> None:
    out = tiny_run["out"]
    assert out.count("GPU available:") == 1
    assert out.count("TPU available:") == 1
    assert "litlogger" not in out
    assert "FLOPs" not in out and "Total Flops" not in out
    assert "LeafSpec" not in out  # Lightning's pytree FutureWarning
    assert out.count("Trainable params") == 2  # one model summary per stage


def test_the_end_lists_timings_checkpoints_and_pasteable_next_commands(tiny_run: dict) -> None:
    out = tiny_run["out"]
    timings = out[out.index("Timings:") :]
    for stage, phase in [("contrastive", "fit"), ("head", "fit"), ("head", "test")]:
        assert re.search(rf"{stage}\s+{phase}\s+\d+\.\d s", timings), (stage, phase)
    commands = [line.strip() for line in out.splitlines() if line.strip().startswith("mulvprl-")]
    assert [c.split()[0] for c in commands] == ["mulvprl-eval", "mulvprl-fly", "mulvprl-compare"]
    assert "head" in commands[0] and str(tiny_run["cwd"]) not in commands[0]  # relative
    # The printed command works as pasted (the run folder's name holds `=` and `,`).
    evaluate = [sys.executable, "-m", "mulvprl.apps.eval", *shlex.split(commands[0])[1:]]
    result = subprocess.run(
        [*evaluate, "pictures=false"], cwd=tiny_run["cwd"], env=ENV, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert (tiny_run["run_dir"] / "eval").is_dir()
    assert (tiny_run["cwd"] / shlex.split(commands[2])[1]).is_dir()
    results = next(line for line in out.splitlines() if line.startswith("Results: "))
    assert (tiny_run["cwd"] / results.removeprefix("Results: ")).is_file()


def test_train_log_has_the_whole_log_without_progress_bars(tiny_run: dict) -> None:
    log = (tiny_run["run_dir"] / "train.log").read_text()
    assert "GPU available:" in log
    assert log.count("Trainable params") == 2
    assert "contrastive: fit took" in log and "head: test took" in log
    assert "━" not in log
    assert "[py.warnings][WARNING]" in log  # e.g. Lightning's log_every_n_steps note


def test_progress_bar_names_the_stage() -> None:
    from mulvprl.training.console import StageProgressBar

    bar = StageProgressBar(stage="contrastive")

    class Trainer:
        max_epochs = 3

    bar._trainer = Trainer()
    assert bar._get_train_description(2).strip() == "contrastive · epoch 3/3"
