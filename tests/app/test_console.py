"""What mulvprl-train shows and keeps: stage names, one summary per stage, no third-party notices,
phase timings, the commands that come next, and the whole log in train.log (issue 15 point 10);
the loss on the bar, whether each stage learned, the test metrics once, and what mulvprl-eval and
mulvprl-fly did in their logs (issue 24)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from shared import train_command

BIN = Path(sys.executable).parent
# As in a shell with the venv activated: its entry points first on PATH.
ENV = {
    **os.environ,
    "OMP_NUM_THREADS": "1",
    "PYTHONWARNINGS": "default",
    "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}",
}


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


def test_lightning_notices_are_gone_and_device_lines_are_in_the_log_only(tiny_run: dict) -> None:
    out = tiny_run["out"]
    for line in ("GPU available:", "TPU available:", "Seed set to", "`Trainer.fit` stopped"):
        assert line not in out, line
    assert "Restoring states from" not in out and "Loaded model weights" not in out
    assert "Previous log files" not in out
    assert "Test metric" not in out  # Lightning's test table: the results table has them
    assert out.count("test/loss") == 1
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
        [*evaluate, "maps=[tsne]", "max_points=40", "max_trajectories=1"],
        cwd=tiny_run["cwd"],
        env=ENV,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    # mulvprl-eval says what it does, prints its metrics as a table, and keeps its log.
    eval_out = result.stdout + result.stderr
    assert "drawing the tsne map" in eval_out
    assert re.search(r"│ test/coll_acc +│ +\d\.\d{4} │", eval_out), eval_out[-2000:]
    assert "GPU available:" not in eval_out
    eval_log = (tiny_run["run_dir"] / "eval" / "head-best" / "testing" / "eval.log").read_text()
    assert "evaluating" in eval_log and "drawing the tsne map" in eval_log
    assert (tiny_run["cwd"] / shlex.split(commands[2])[1]).is_dir()
    results = next(line for line in out.splitlines() if line.startswith("Results: "))
    assert (tiny_run["cwd"] / results.removeprefix("Results: ")).is_file()


def test_train_log_has_the_whole_log_without_progress_bars(tiny_run: dict) -> None:
    log = (tiny_run["run_dir"] / "train.log").read_text()
    assert log.count("GPU available:") == 1
    assert "`Trainer.fit` stopped" in log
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


def test_each_stage_ends_with_its_validation_against_the_references(tiny_run: dict) -> None:
    out = tiny_run["out"]
    assert re.search(r"contrastive: val loss \d", out)
    (line,) = [line for line in out.splitlines() if "head: val " in line]
    assert re.search(r"collision accuracy \d\.\d{3}", line), line
    assert "steer RMSE" in line or "steer" not in line  # the tiny validation may hold no steering


def test_fly_keeps_its_log(tiny_run: dict) -> None:
    ckpt = tiny_run["run_dir"] / "head" / "best.ckpt"
    command = [sys.executable, "-m", "mulvprl.apps.fly", f"ckpt={ckpt}", "limits.max_time_s=2"]
    result = subprocess.run(command, cwd=tiny_run["cwd"], env=ENV, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    (log,) = (tiny_run["cwd"] / "outputs" / "flights").rglob("fly.log")
    text = log.read_text()
    assert "flying" in text and " after " in text  # what it flew, and how it ended


REFERENCES = {"val/steer_rmse_constant": 0.33, "val/coll_acc_majority": 0.508}


@pytest.mark.parametrize(
    ("metrics", "line", "learned"),
    [
        (
            {"val/steer_rmse": 0.21, "val/coll_acc": 0.508, **REFERENCES},
            "head: val steer RMSE 0.210 (constant 0.330), "
            "collision accuracy 0.508 = majority: not learned",
            False,
        ),
        (
            {"val/steer_rmse": 0.21, "val/coll_acc": 0.9, **REFERENCES},
            "head: val steer RMSE 0.210 (constant 0.330), "
            "collision accuracy 0.900 (majority 0.508)",
            True,
        ),
        (
            {"val/steer_rmse": 0.35, "val/coll_acc": 0.4, **REFERENCES},
            "head: val steer RMSE 0.350 (constant 0.330): not learned, "
            "collision accuracy 0.400 (majority 0.508): not learned",
            False,
        ),
        ({"val/steer_rmse": 0.2}, "head: val steer RMSE 0.200", True),  # no references
        (
            {"val/coll_acc": 0.973, "val/coll_false_alarm_free": 0.066, **REFERENCES},
            "head: val collision accuracy 0.973 (majority 0.508), free-view false alarms 0.066: "
            "reads free views as collisions (a slow flight)",
            False,
        ),
        ({"val/coll_false_alarm_free": 0.003}, "head: val free-view false alarms 0.003", True),
        ({"val/loss": 3.21}, "head: val loss 3.21", True),  # no policy: stage I
        ({}, "head: not validated", True),
    ],
)
def test_validation_line_says_whether_each_task_beat_its_reference(
    metrics: dict, line: str, learned: bool
) -> None:
    from mulvprl.training.console import validation_line

    assert validation_line("head", metrics) == (line, learned)


def test_a_stage_that_learned_nothing_is_a_warning(caplog: pytest.LogCaptureFixture) -> None:
    from mulvprl.training.console import log_validation

    caplog.set_level("INFO", logger="mulvprl.training.console")
    log_validation("head", {"val/coll_acc": 0.508, "val/coll_acc_majority": 0.508})
    log_validation("head", {"val/coll_acc": 0.9, "val/coll_acc_majority": 0.508})
    assert [r.levelname for r in caplog.records] == ["WARNING", "INFO"]


def test_lightning_records_of_mulvprl_choices_are_for_the_log_file_only() -> None:
    import logging

    from mulvprl.apps.console import OncePerProcess

    def record(message: str, name: str = "lightning.pytorch.utilities.rank_zero"):
        return logging.LogRecord(name, logging.INFO, "", 0, message, None, None)

    console, file = OncePerProcess(console=True), OncePerProcess()
    noise = ["GPU available: False, used: False", "`Trainer.fit` stopped: `max_epochs=1` reached."]
    for message in noise:
        assert not console.filter(record(message)) and file.filter(record(message))
    assert not file.filter(record(noise[0]))  # the device lines once per process
    assert console.filter(record("head: fit took 1.0 s", "mulvprl.training.console"))
    assert not file.filter(record("💡 Tip: try litlogger"))


def test_optuna_storage_migrations_are_not_logged() -> None:
    import logging.config

    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose("train", return_hydra_config=True)
    alembic = logging.getLogger("alembic")
    for key in ("hydra_logging", "job_logging"):  # the sweeper's process, and each job's
        alembic.setLevel(logging.NOTSET)
        loggers = OmegaConf.to_container(cfg.hydra[key].get("loggers") or {})
        logging.config.dictConfig({"version": 1, "incremental": True, "loggers": loggers})
        assert alembic.level == logging.WARNING, key


def test_the_loss_is_on_the_progress_bar(compose_train) -> None:
    import lightning.pytorch as pl
    from hydra.utils import instantiate

    cfg = compose_train("debug=smoke")
    trainer = pl.Trainer(
        max_steps=1,
        limit_val_batches=0,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
    )
    trainer.fit(instantiate(cfg.stages.contrastive.module), datamodule=instantiate(cfg.data))
    assert list(trainer.progress_bar_metrics) == ["train/loss"]
    assert "train/beta" in trainer.callback_metrics  # the loss's parts: in the loggers only


def test_next_commands_run_as_this_shell_can(tmp_path: Path, monkeypatch) -> None:
    from mulvprl.apps.console import command, next_steps

    monkeypatch.setenv("PATH", f"{BIN}{os.pathsep}{os.environ['PATH']}")
    assert command("mulvprl-eval") == "mulvprl-eval"  # an activated venv
    monkeypatch.setenv("PATH", str(tmp_path))  # not activated: the venv's own
    monkeypatch.chdir(tmp_path)
    assert command("mulvprl-eval") == str((BIN / "mulvprl-eval").resolve())
    monkeypatch.chdir(BIN.parent.parent)
    assert command("mulvprl-eval") == f"{BIN.parent.name}/bin/mulvprl-eval"
    run = tmp_path / "runs" / "deepexplorer_sil" / "sim" / "default"
    lines = next_steps(run, {"train": str(run / "train" / "best.ckpt")}, "train", collision=False)
    (fly,) = [line for line in lines if "mulvprl-fly" in line]
    assert fly.endswith("world=corridor1 coll_ckpt=COLL_CKPT")
    assert any("COLL_CKPT:" in line for line in lines)


def test_the_csv_loggers_note_on_deleting_old_logs_is_dropped() -> None:
    """It is not so: a resumed stage's CSV logger keeps its rows (mulvprl.training.loggers)."""
    import warnings

    from mulvprl.apps.console import drop_third_party_warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        drop_third_party_warnings()
        warnings.warn(
            "Experiment logs directory csv exists and is not empty. Previous log files in this "
            "directory will be deleted when the new ones are saved!",
            stacklevel=1,
        )
        warnings.warn("a warning of mulvprl's own", stacklevel=1)
    assert [str(w.message) for w in caught] == ["a warning of mulvprl's own"]
