"""Crashes, kills and full disks: a run never loses finished work and resumes exactly."""

from __future__ import annotations

import csv
import errno
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import torch
from shared import train_command

from mulvprl import training
from mulvprl.errors import CheckpointError, MulvprlError

RUN = ("mulvprl", "sim")


def cli(tmp_path: Path, root: Path, *args: str, multirun: bool = False) -> list[str]:
    return train_command(
        tmp_path,
        root,
        "data.batch_size=4",
        "trainer.max_epochs=2",
        "trainer.limit_train_batches=4",
        "trainer.limit_val_batches=2",
        "trainer.limit_test_batches=2",
        "trainer.deterministic=true",
        "trainer.enable_model_summary=false",
        "callbacks.last_checkpoint.every_n_train_steps=1",
        "report=false",
        *args,
        multirun=multirun,
    )


ENV = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}


def runs_dir(tmp_path: Path) -> Path:
    return tmp_path / "outputs" / "runs" / RUN[0] / RUN[1]


def kill_when(command: list[str], condition: Callable[[], bool], timeout: float = 300) -> None:
    """Start `command`, SIGKILL it as soon as `condition()` holds."""
    process = subprocess.Popen(
        command, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.monotonic() + timeout
    while not condition():
        assert process.poll() is None, "the run ended before the kill point"
        assert time.monotonic() < deadline, "kill point never reached"
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()


def final_weights(run_dir: Path) -> dict[str, torch.Tensor]:
    return torch.load(run_dir / "head" / "last.ckpt", weights_only=True)["state_dict"]


def file_exists(pattern: str, root: Callable[[], Path]) -> Callable[[], bool]:
    return lambda: root().is_dir() and any(root().glob(pattern))


@pytest.fixture(scope="module")
def reference(tiny_sim_root: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    tmp = tmp_path_factory.mktemp("reference")
    subprocess.run(cli(tmp, tiny_sim_root), env=ENV, check=True, capture_output=True)
    (run_dir,) = runs_dir(tmp).iterdir()
    return {
        "weights": final_weights(run_dir),
        "metrics": json.loads((run_dir / "metrics.json").read_text()),
        "csv": logged_rows(run_dir),
    }


def logged_rows(run_dir: Path) -> dict[str, list[dict[str, str]]]:
    """Each stage's metrics.csv rows, without the empty cells (the header may order columns
    differently when a resumed run met the keys in another order)."""
    rows = {}
    for stage in ("contrastive", "head"):
        with open(run_dir / stage / "csv" / "metrics.csv", newline="") as f:
            rows[stage] = [{k: v for k, v in row.items() if v != ""} for row in csv.DictReader(f)]
    return rows


@pytest.mark.parametrize(
    "kill_point",
    [
        "*/contrastive/last.ckpt",  # mid stage I (checkpoints every step)
        "*/contrastive/done.json",  # between the stages
        "*/head/last.ckpt",  # mid stage II
    ],
)
def test_sigkill_then_rerun_ends_bitwise_like_uninterrupted(
    tiny_sim_root: Path, tmp_path: Path, reference: dict, kill_point: str
) -> None:
    command = cli(tmp_path, tiny_sim_root)
    kill_when(command, file_exists(kill_point, lambda: runs_dir(tmp_path)))
    (run_dir,) = runs_dir(tmp_path).iterdir()
    assert not (run_dir / "metrics.json").exists()
    subprocess.run(command, env=ENV, check=True, capture_output=True)
    weights = final_weights(run_dir)
    for key, value in reference["weights"].items():
        assert torch.equal(value, weights[key]), key
    metrics = json.loads((run_dir / "metrics.json").read_text())
    for key, value in reference["metrics"].items():
        if key.startswith("test/"):
            assert metrics[key] == value, key


def logged_epoch(root: Path, stage: str, epoch: int) -> Callable[[], bool]:
    """True once the stage's metrics.csv has a row of `epoch` (0-based)."""

    def reached() -> bool:
        for path in root.glob(f"*/{stage}/csv/metrics.csv"):
            with open(path, newline="") as f:
                if any(row.get("epoch") == str(epoch) for row in csv.DictReader(f)):
                    return True
        return False

    return reached


@pytest.mark.parametrize("stage", ["contrastive", "head"])
def test_sigkill_then_rerun_keeps_every_logged_row_once(
    tiny_sim_root: Path, tmp_path: Path, reference: dict, stage: str
) -> None:
    # Issue 15 point 4: the rerun used to rewrite metrics.csv, losing the rows before the kill.
    command = cli(tmp_path, tiny_sim_root)
    kill_when(command, logged_epoch(runs_dir(tmp_path), stage, 1))  # in the second epoch
    (run_dir,) = runs_dir(tmp_path).iterdir()
    subprocess.run(command, env=ENV, check=True, capture_output=True)
    rows = logged_rows(run_dir)
    for name, expected in reference["csv"].items():
        assert rows[name] == expected, name


def test_truncated_last_checkpoint_falls_back_to_an_older_one(
    compose_train, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    cfg = compose_train("trainer.max_epochs=2", "trainer.limit_train_batches=3", "report=false")
    run_dir = tmp_path / "run"
    training.train_stages(cfg, run_dir)
    # Pretend stage II crashed after a torn write of last.ckpt.
    (run_dir / "head" / "done.json").unlink()
    (run_dir / "metrics.json").unlink()
    last = run_dir / "head" / "last.ckpt"
    last.write_bytes(last.read_bytes()[:1000])
    metrics = training.train_stages(cfg, run_dir)
    assert "test/steer_rmse" in metrics
    assert "unreadable checkpoint" in caplog.text and "last.ckpt" in caplog.text


def test_full_disk_while_checkpointing_keeps_the_previous_checkpoint(
    compose_train, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cfg = compose_train("trainer.max_epochs=2", "trainer.limit_train_batches=2", "report=false")
    run_dir = tmp_path / "run"
    saves = []
    real_save = torch.save

    def save(obj, f, *args, **kwargs):
        saves.append(f)
        if len(saves) > 2:  # the first checkpoints fit, then the disk is full
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_save(obj, f, *args, **kwargs)

    monkeypatch.setattr(torch, "save", save)
    with pytest.raises(CheckpointError, match="No space left on device"):
        training.train_stages(cfg, run_dir)
    stage_files = sorted(p.name for p in (run_dir / "contrastive").glob("*ckpt*"))
    assert not [name for name in stage_files if name.endswith(".tmp")]
    torch.load(run_dir / "contrastive" / "last.ckpt", weights_only=True)  # still a good file


def test_sweep_killed_after_two_jobs_reruns_only_the_rest(
    tiny_sim_root: Path, tmp_path: Path
) -> None:
    command = cli(tmp_path, tiny_sim_root, "seed=1,2,3,4", multirun=True)
    finished = lambda: len(list(runs_dir(tmp_path).glob("*/metrics.json"))) >= 2  # noqa: E731
    kill_when(command, finished)
    first = {p: p.stat().st_mtime_ns for p in runs_dir(tmp_path).glob("*/metrics.json")}
    assert len(first) == 2
    result = subprocess.run(command, env=ENV, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    after = {p: p.stat().st_mtime_ns for p in runs_dir(tmp_path).glob("*/metrics.json")}
    assert len(after) == 4
    for path, mtime in first.items():
        assert after[path] == mtime, f"{path} was trained again"
    assert (result.stdout + result.stderr).count("Run already finished") == 2


def test_a_failing_job_does_not_stop_the_sweep(tiny_sim_root: Path, tmp_path: Path) -> None:
    missing = tmp_path / "missing-dataset"
    command = cli(tmp_path, tiny_sim_root, f"data.root={missing},{tiny_sim_root}", multirun=True)
    result = subprocess.run(command, env=ENV, capture_output=True, text=True)
    assert result.returncode != 0  # the sweep as a whole failed...
    assert len(list(runs_dir(tmp_path).glob("*/metrics.json"))) == 1  # ...after the good job ran
    report = result.stderr[result.stderr.index("job(s) of the sweep failed") - 2 :]
    assert report.startswith("1 job(s)") and "missing-dataset" in report


def test_metrics_are_written_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from mulvprl.run_dir import write_json_atomic

    target = tmp_path / "metrics.json"
    write_json_atomic(target, {"a": 1})

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(json, "dump", full)
    with pytest.raises(MulvprlError, match=r"metrics\.json.*No space left"):
        write_json_atomic(target, {"a": 2})
    assert json.loads(target.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]


def test_second_identical_run_names_the_holder_and_exits_1(
    tiny_sim_root: Path, tmp_path: Path
) -> None:
    # Issue 15 point 5: both used to train into one run directory (`-v1` checkpoints).
    command = cli(tmp_path, tiny_sim_root, "trainer.max_epochs=1000")  # still training then
    first = subprocess.Popen(command, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        started = file_exists("*/contrastive/last.ckpt", lambda: runs_dir(tmp_path))
        deadline = time.monotonic() + 300
        while not started():
            assert first.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        second = subprocess.run(command, env=ENV, capture_output=True, text=True, timeout=120)
        assert first.poll() is None  # the second run is refused while the first trains on
    finally:
        first.kill()
        first.wait()
    assert second.returncode == 1
    (run_dir,) = runs_dir(tmp_path).iterdir()
    last = second.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: {run_dir}: in use by pid {first.pid} on ")
    assert not list(run_dir.rglob("*-v1.ckpt"))


def test_run_lock_of_a_killed_process_is_taken_over(tmp_path: Path) -> None:
    from mulvprl.run_dir import RunLockedError, run_lock

    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import time; from pathlib import Path; from mulvprl.run_dir import run_lock\n"
            f"with run_lock(Path({str(tmp_path)!r})):\n"
            "    print('locked', flush=True); time.sleep(600)",
        ],
        env=ENV,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "locked"
    held = f"in use by pid {holder.pid} on .* since "
    with pytest.raises(RunLockedError, match=held), run_lock(tmp_path):
        pass
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    with run_lock(tmp_path):  # the kernel released the dead holder's lock
        assert f"pid {os.getpid()} " in (tmp_path / ".lock").read_text()


def test_the_processes_of_one_ddp_run_are_one_lock_holder(
    tiny_sim_root: Path, tmp_path: Path
) -> None:
    # Lightning's launcher re-runs the command for rank 1 in the same run directory.
    command = cli(tmp_path, tiny_sim_root, "trainer=ddp_cpu", "trainer.max_epochs=1")
    result = subprocess.run(command, env=ENV, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    (run_dir,) = runs_dir(tmp_path).iterdir()
    assert (run_dir / "metrics.json").is_file()
    assert not list(run_dir.rglob("*-v1.ckpt"))


def test_failed_starts_leave_nothing_that_compare_lists(
    tiny_sim_root: Path, tmp_path: Path
) -> None:
    # Issue 15 point 7: each failed command used to leave an "unfinished" run for compare.
    from mulvprl.compare import find_runs

    outputs = tmp_path / "outputs"
    bad_data = subprocess.run(
        cli(tmp_path, tmp_path / "no-such-dataset"), env=ENV, capture_output=True, text=True
    )
    assert bad_data.returncode == 1 and "no-such-dataset" in bad_data.stderr
    (tmp_path / "empty").mkdir()
    empty = subprocess.run(
        cli(tmp_path, tmp_path / "empty"), env=ENV, capture_output=True, text=True
    )
    assert empty.returncode == 1, empty.stderr[-2000:]
    flight = subprocess.run(
        [
            sys.executable,
            "-m",
            "mulvprl.apps.fly",
            f"paths.output_dir={outputs}",
            f"ckpt={tmp_path / 'missing.ckpt'}",
        ],
        env=ENV,
        capture_output=True,
        text=True,
    )
    assert flight.returncode == 1 and "missing.ckpt" in flight.stderr
    runs, skipped = find_runs([outputs]) if outputs.is_dir() else ([], [])
    assert runs == [] and skipped == []
