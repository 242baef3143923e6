"""Rerunning a finished run: `resume=false` never loses it to a failed start, and a logger that
has not logged it gets its history without training again (issue #24)."""

from __future__ import annotations

import csv
from pathlib import Path

import lightning.pytorch as pl
import pytest

from mulvprl import training
from mulvprl.errors import MulvprlError


def files(run_dir: Path) -> dict[str, bytes]:
    """Every file of a run directory, by its path there."""
    return {str(p.relative_to(run_dir)): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}


@pytest.fixture
def finished(compose_train, tmp_path: Path) -> tuple[Path, dict[str, bytes]]:
    run_dir = tmp_path / "run"
    training.train_run(compose_train("debug=smoke"), run_dir)
    return run_dir, files(run_dir)


def test_a_failed_resume_false_start_puts_the_finished_run_back(
    finished, compose_train, tmp_path: Path
) -> None:
    run_dir, before = finished
    assert {"metrics.json", "head/done.json", "head/best.ckpt", "contrastive/last.ckpt"} <= set(
        before
    )
    (tmp_path / "empty").mkdir()
    failing = compose_train("debug=smoke", "resume=false", f"data.root={tmp_path / 'empty'}")
    with pytest.raises(MulvprlError, match="empty"):
        training.train_run(failing, run_dir)
    assert files(run_dir) == before  # byte for byte, nothing set aside left over


def test_an_interrupted_resume_false_run_puts_the_finished_run_back(
    finished, compose_train, monkeypatch: pytest.MonkeyPatch
) -> None:
    run_dir, before = finished

    def interrupted(self, *args, **kwargs):
        (Path(self.default_root_dir) / "partial.ckpt").write_bytes(b"new run")
        raise KeyboardInterrupt

    monkeypatch.setattr(pl.Trainer, "fit", interrupted)
    with pytest.raises(KeyboardInterrupt):
        training.train_run(compose_train("debug=smoke", "resume=false"), run_dir)
    assert files(run_dir) == before


def test_a_resume_false_run_that_finishes_replaces_the_old_one_in_place(
    finished, compose_train
) -> None:
    run_dir, before = finished
    metrics = training.train_run(compose_train("debug=smoke", "resume=false"), run_dir)
    after = files(run_dir)
    assert not list(run_dir.glob(".previous-*"))
    assert after["head/best.ckpt"] != before["head/best.ckpt"]  # trained again (new timestamps)
    assert Path(metrics["checkpoints"]["head"]) == run_dir / "head" / "best.ckpt"
    assert Path(metrics["checkpoints"]["head"]).is_file()


def csv_scalars(path: Path) -> dict[str, list[tuple[int, float]]]:
    scalars: dict[str, list[tuple[int, float]]] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            step = int(row.pop("step"))
            for key, value in row.items():
                if value != "":
                    scalars.setdefault(key, []).append((step, float(value)))
    return scalars


def tensorboard_scalars(folder: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(folder), size_guidance={"scalars": 0})
    events.Reload()
    return {
        tag: [(e.step, e.value) for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]
    }


def test_a_finished_run_is_sent_to_a_logger_that_did_not_log_it(
    compose_train, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    run_dir = tmp_path / "run"
    first = training.train_stages(compose_train("debug=smoke"), run_dir)  # CSV only
    assert not (run_dir / "head" / "tensorboard").exists()

    def no_fit(*args, **kwargs):
        raise AssertionError("a finished run must not be trained again")

    monkeypatch.setattr(pl.Trainer, "fit", no_fit)
    monkeypatch.setattr(pl.Trainer, "test", no_fit)
    again = compose_train("debug=smoke", "logger=tensorboard")
    assert training.train_stages(again, run_dir) == first
    for stage in ("contrastive", "head"):
        expected = csv_scalars(run_dir / stage / "csv" / "metrics.csv")
        logged = tensorboard_scalars(run_dir / stage / "tensorboard")
        assert set(logged) == set(expected), stage
        for tag, points in expected.items():
            assert [s for s, _ in logged[tag]] == [s for s, _ in points], (stage, tag)
            assert [v for _, v in logged[tag]] == pytest.approx([v for _, v in points], rel=1e-6)
    assert "test/coll_acc" in expected  # the final stage's test rows too
    # sent once: the same command again writes nothing more
    events = sorted((run_dir / "head" / "tensorboard").iterdir())
    training.train_stages(again, run_dir)
    assert sorted((run_dir / "head" / "tensorboard").iterdir()) == events
