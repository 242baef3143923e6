"""DAgger through mulvprl-train: rounds as run directories of their own, each on the previous
round's data plus its policy's visited states, and a rerun that continues where it stopped."""

from __future__ import annotations

import json
from pathlib import Path

import lightning.pytorch as pl
import pytest
import torch
from shared import compose_config

from mulvprl import training
from mulvprl.datamodules.layout import read_split
from mulvprl.errors import MulvprlError
from mulvprl.tasks import TRAINING
from mulvprl.training import dagger
from mulvprl.training.console import PhaseTimer
from mulvprl.training.sim_data import recorder_options

DAGGER = (
    "debug=smoke",
    "dagger.rounds=1",
    "dagger.scale=tiny",
    "dagger.seed=0",
    "dagger.time_limit_s=3",
)


def fits(monkeypatch) -> list[str]:
    """The stage folders Trainer.fit trains, in order."""
    fitted: list[str] = []
    fit = pl.Trainer.fit

    def counting(self, *args, **kwargs):
        fitted.append(self.default_root_dir)
        return fit(self, *args, **kwargs)

    monkeypatch.setattr(pl.Trainer, "fit", counting)
    return fitted


def test_one_dagger_round_end_to_end_and_resumed(
    compose_train, tiny_sim_root: Path, tmp_path: Path, monkeypatch
) -> None:
    cfg = compose_train(*DAGGER)
    run_dir = tmp_path / "run"
    metrics = training.train_run(cfg, run_dir, log_file="train.log")
    data = run_dir / "round1" / "data"
    names = {t.name for t in read_split(data, TRAINING)}
    base = {t.name for t in read_split(tiny_sim_root, TRAINING)}
    added = names - base
    assert base < names and added
    assert all(n.startswith(("dagger1_steer", "dagger1_collision")) for n in added)
    assert metrics["dagger/experiments"] * 2 == len(added)
    assert metrics["dagger/frames"] > 0
    # the run's results are the last round's, trained on its dataset
    last = json.loads((run_dir / "round1" / "metrics.json").read_text())
    assert {k: v for k, v in metrics.items() if not k.startswith("dagger/")} == last
    assert json.loads((run_dir / "metrics.json").read_text()) == metrics
    head = torch.load(metrics["checkpoints"]["head"], weights_only=False)
    assert head["mulvprl"]["config"]["data"]["root"] == str(data)
    assert Path(metrics["checkpoints"]["contrastive"]).parent == run_dir / "round1" / "contrastive"

    # interrupted in round 1's stage II: a rerun trains that stage only, on the same data
    for path in (run_dir / "metrics.json", run_dir / "round1" / "metrics.json"):
        path.unlink()
    for path in (run_dir / "round1" / "head").iterdir():
        path.unlink() if path.is_file() else None
    (run_dir / "round1" / "head" / "done.json").unlink(missing_ok=True)
    written = (data / "dagger.json").stat().st_mtime_ns
    fitted = fits(monkeypatch)
    monkeypatch.setattr(dagger, "fly_visits", lambda *a, **k: pytest.fail("flew again"))
    again = training.train_run(cfg, run_dir, log_file="train.log")
    assert [Path(f).name for f in fitted] == ["head"] and "round1" in fitted[0]
    assert (data / "dagger.json").stat().st_mtime_ns == written
    assert again["dagger/frames"] == metrics["dagger/frames"]


def test_retrain_final_reuses_round_zeros_earlier_stages(
    compose_train, tmp_path: Path, monkeypatch
) -> None:
    cfg = compose_train(*DAGGER, "dagger.retrain=final", "dagger.worlds=1")
    run_dir = tmp_path / "run"
    fitted = fits(monkeypatch)
    metrics = dagger.train_dagger(cfg, run_dir, dagger.DaggerOptions(**cfg.dagger), PhaseTimer())
    assert [Path(f).parts[-2:] for f in fitted] == [
        ("round0", "contrastive"),
        ("round0", "head"),
        ("round1", "head"),
    ]
    assert Path(metrics["checkpoints"]["contrastive"]).parent == run_dir / "round0" / "contrastive"
    assert metrics["dagger/experiments"] == 1  # one world, one flight


def test_dagger_needs_the_datasets_worlds(compose_train, tmp_path: Path) -> None:
    # The tiny dataset's training worlds are those of scale=tiny, not of seed 1's small scale.
    cfg = compose_train(*DAGGER, "dagger.scale=small", "dagger.seed=1", "dagger.retrain=final")
    with pytest.raises(MulvprlError, match="not one of"):
        dagger.train_dagger(cfg, tmp_path / "run", dagger.DaggerOptions(**cfg.dagger), PhaseTimer())
    with pytest.raises(MulvprlError, match=r"dagger\.retrain=some"):
        training.train_run(compose_train(*DAGGER, "dagger.retrain=some"), tmp_path / "x")


def test_the_recorder_options_are_the_data_configs() -> None:
    cfg = compose_config(
        "data.root=/nowhere", "data.simulate.collision_label=ttc", "data.simulate.scale=tiny"
    )
    options = recorder_options(cfg.data, "dagger", cfg.dagger.scale, cfg.dagger.seed)
    assert (options.scale, options.collision_label, options.width) == ("tiny", "ttc", 128)
    other = compose_config("data.root=/nowhere", "dagger.seed=3")
    assert recorder_options(other.data, "dagger", None, other.dagger.seed).seed == 3
    assert recorder_options(other.data, "flight_validation", None, None).seed == 0


def test_dagger_flies_the_collision_head_as_trained(tmp_path: Path, monkeypatch) -> None:
    # As mulvprl-fly's default flies it: a calibration file beside the checkpoint changes nothing.
    asked: dict = {}

    class Loaded(Exception):
        pass

    def load_policy(ckpt, **kwargs):
        asked.update(kwargs)
        raise Loaded

    monkeypatch.setattr(dagger, "load_policy", load_policy)
    options = dagger.DaggerOptions(rounds=2)
    with pytest.raises(Loaded):
        dagger.dagger_data(options, 2, tmp_path / "out", tmp_path, "x.ckpt", [], None, (64, 48), 0)
    assert asked["calibration"] == "none"


def test_a_failed_resume_false_start_keeps_the_finished_dagger_run(
    compose_train, tmp_path: Path
) -> None:
    run_dir = tmp_path / "run"
    options = (*DAGGER, "dagger.retrain=final", "dagger.worlds=1")
    training.train_run(compose_train(*options), run_dir)

    def files() -> dict[str, bytes]:
        return {
            str(p.relative_to(run_dir)): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()
        }

    before = files()
    assert "round1/head/best.ckpt" in before and "metrics.json" in before
    (tmp_path / "empty").mkdir()
    failing = compose_train(*options, "resume=false", f"data.root={tmp_path / 'empty'}")
    with pytest.raises(MulvprlError):
        training.train_run(failing, run_dir)
    assert files() == before
