"""The training app end to end on tiny simulator data: stages, metrics.json, resume, freezing."""

from __future__ import annotations

import json
from pathlib import Path

import lightning.pytorch as pl
import pytest
import torch
from hydra.utils import instantiate
from shared import compose_config

import mulvprl.conf
from mulvprl import training
from mulvprl.apps.user_errors import find_user_error
from mulvprl.errors import CheckpointError
from mulvprl.resolvers import run_slug

EXPERIMENT_DIR = Path(mulvprl.conf.__file__).parent / "experiment"
EXPERIMENTS = sorted(p.stem for p in EXPERIMENT_DIR.glob("*.yaml"))
REQUIRED = [
    "params/total",
    "params/trainable",
    "test/steer_rmse",
    "test/steer_eva",
    "test/coll_acc",
    "test/coll_f1",
    "test/steer_rmse_constant",
    "test/coll_acc_majority",
]


def test_smoke_pipeline_writes_metrics(compose_train, tmp_path: Path) -> None:
    # Every test batch: the first two hold collision frames only.
    cfg = compose_train("debug=smoke", "trainer.limit_test_batches=null")
    run_dir = tmp_path / "run"
    metrics = training.train_stages(cfg, run_dir)
    on_disk = json.loads((run_dir / "metrics.json").read_text())
    assert on_disk == metrics
    for key in REQUIRED:
        assert key in metrics, key
    assert metrics["system"] == "mulvprl"
    for stage in ("contrastive", "head"):
        assert (run_dir / stage / "last.ckpt").is_file()
        assert (run_dir / stage / "done.json").is_file()
    # Stage II trains the two Linear(128, 1) heads only; the total counts the frozen backbone too.
    assert metrics["params/trainable"] == 258


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_experiment_is_named_after_its_file(name: str) -> None:
    assert compose_config(f"experiment={name}", "data.root=/x").system == name


def test_a_test_limited_to_its_first_batches_records_only_their_frames(
    compose_train, tmp_path: Path
) -> None:
    cfg = compose_train("debug=smoke")  # 2 test batches of 8
    metrics = training.train_stages(cfg, tmp_path / "run")
    assert (metrics["test/frames_coll"], metrics["test/frames_steer"]) == (16, 0)
    everything = instantiate(cfg.data).scored_frames("testing")
    assert metrics["test/frames_hash"] != everything["frames_hash"]
    assert "test/steer_rmse" not in metrics


def test_finished_run_is_not_retrained(compose_train, tmp_path: Path, monkeypatch) -> None:
    cfg = compose_train("debug=smoke")
    run_dir = tmp_path / "run"
    first = training.train_stages(cfg, run_dir)

    def no_fit(*args, **kwargs):
        raise AssertionError("a finished run must not be trained again")

    monkeypatch.setattr(pl.Trainer, "fit", no_fit)
    assert training.train_stages(cfg, run_dir) == first


def test_frozen_backbone_is_unchanged_by_stage_two(compose_train, tmp_path: Path) -> None:
    cfg = compose_train("debug=smoke", "trainer.limit_train_batches=3")
    run_dir = tmp_path / "run"
    metrics = training.train_stages(cfg, run_dir)
    stage_one = torch.load(metrics["checkpoints"]["contrastive"], weights_only=False)["state_dict"]
    stage_two = torch.load(run_dir / "head" / "last.ckpt", weights_only=False)["state_dict"]
    backbone = [k for k in stage_one if k.startswith("backbone.")]
    assert any("running_mean" in k for k in backbone)
    for key in backbone:
        assert torch.equal(stage_one[key], stage_two[key]), key
    head_keys = [k for k in stage_two if k.startswith("heads.")]
    assert head_keys


class Crash(Exception):
    pass


class CrashAfter(pl.Callback):
    """Raises after `steps` optimisation steps of the given stage (a stand-in for a kill)."""

    def __init__(self, stage_dir: str, steps: int) -> None:
        self.stage_dir, self.steps = stage_dir, steps

    def on_train_batch_end(self, trainer, *args) -> None:
        if trainer.default_root_dir.endswith(self.stage_dir) and trainer.global_step >= self.steps:
            raise Crash


@pytest.mark.parametrize(("stage", "steps"), [("contrastive", 3), ("contrastive", 5), ("head", 5)])
def test_resume_after_crash_matches_uninterrupted_run(
    compose_train, tmp_path: Path, monkeypatch, stage: str, steps: int
) -> None:
    # 4 batches per epoch, checkpoints every 2 steps: crashes mid-epoch and between epochs.
    overrides = (
        "data.batch_size=4",
        "trainer.max_epochs=2",
        "trainer.limit_train_batches=4",
        "trainer.limit_val_batches=2",
        "trainer.limit_test_batches=null",  # the first batches hold collision frames only
        "trainer.deterministic=true",
        "callbacks.last_checkpoint.every_n_train_steps=2",
        "report=false",
    )
    cfg = compose_train(*overrides)
    reference = training.train_stages(cfg, tmp_path / "reference")

    build = training.stages.build_callbacks
    monkeypatch.setattr(
        training.stages,
        "build_callbacks",
        lambda *a, **k: [*build(*a, **k), CrashAfter(stage, steps)],
    )
    with pytest.raises(Crash):
        training.train_stages(cfg, tmp_path / "resumed")
    assert not (tmp_path / "resumed" / "metrics.json").exists()
    monkeypatch.setattr(training.stages, "build_callbacks", build)
    resumed = training.train_stages(cfg, tmp_path / "resumed")

    def weights(run: Path) -> dict[str, torch.Tensor]:
        return torch.load(run / "head" / "last.ckpt", weights_only=False)["state_dict"]

    ref_w, res_w = weights(tmp_path / "reference"), weights(tmp_path / "resumed")
    assert ref_w.keys() == res_w.keys()
    for key in ref_w:
        assert torch.equal(ref_w[key], res_w[key]), key
    for key in ("test/steer_rmse", "test/coll_acc", "test/loss"):
        assert resumed[key] == reference[key]


def test_stage_two_with_a_foreign_checkpoint_names_it(compose_train, tmp_path: Path) -> None:
    cfg = compose_train("debug=smoke")
    other = compose_train("debug=smoke", "data.width=96", "data.height=72")
    stage_one = instantiate(other.stages.contrastive.module)
    foreign = tmp_path / "other.ckpt"
    torch.save({"state_dict": stage_one.state_dict()}, foreign)

    def user_error(path: Path) -> str:
        with pytest.raises(Exception) as info:
            instantiate(cfg.stages.head.module, backbone_checkpoint=str(path))
        error = find_user_error(info.value)
        assert isinstance(error, CheckpointError)
        return str(error)

    message = user_error(foreign)
    assert str(foreign) in message
    assert "encoder.tail" in message and "shape" in message
    assert "not found" in user_error(tmp_path / "missing.ckpt")


def test_trainer_overrides_apply_to_every_stage(compose_train) -> None:
    cfg = compose_train("trainer.max_epochs=3")
    for stage in cfg.stages.values():
        assert training.stages.stage_trainer_config(cfg, stage).max_epochs == 3
    cfg = compose_train()
    epochs = [training.stages.stage_trainer_config(cfg, s).max_epochs for s in cfg.stages.values()]
    assert epochs == [cfg.hp.contrastive.epochs, cfg.hp.head.epochs]


def test_hdin_and_dronet_get_table_one_hyperparameters() -> None:
    hdin = compose_config("data=hdin", "data.root=/nowhere")
    assert hdin.stages.contrastive.module.loss.temperature == 0.25
    # Table 1's β schedule, the same object in both stages.
    assert hdin.stages.contrastive.module.loss.beta == hdin.stages.head.module.loss.beta
    assert hdin.stages.head.module.loss.beta.epoch0 == 3
    assert hdin.stages.contrastive.trainer.max_epochs == 100
    assert hdin.data.batch_size == 48
    dronet = compose_config("data=dronet", "data.root=/nowhere")
    assert dronet.stages.contrastive.module.loss.temperature == 0.2
    assert dronet.stages.head.module.loss.beta.decay == 0.2
    assert dronet.stages.contrastive.module.lr_decay == 1e-5
    assert dronet.data.batch_size == 32


def test_run_slug_is_safe_and_bounded() -> None:
    assert run_slug("") == "default"
    assert "/" not in run_slug("data.root=/a/b,seed=1")
    assert len(run_slug("x=" + "y" * 500)) <= 96
    assert run_slug("x=" + "y" * 500) != run_slug("x=" + "y" * 499)


@pytest.mark.parametrize("data", ["hdin", "dronet"])
def test_real_dataset_configs_train_on_their_layout(tiny_sim_root: Path, tmp_path: Path, data: str):
    # The simulator writes the DroNet/HDIN layout, so its folders stand in for the real datasets;
    # each config applies its own preprocessing (HDIN 324×244, DroNet 320×240 → 200×200 crop).
    cfg = compose_config(
        f"data={data}",
        f"data.root={tiny_sim_root}",
        f"paths.output_dir={tmp_path / 'outputs'}",
        "data.batch_size=4",
        "data.num_workers=0",
        "debug=smoke",
        "trainer.limit_train_batches=1",
        "trainer.limit_val_batches=1",
        "trainer.limit_test_batches=1",
        "trainer.accelerator=cpu",
        "logger=csv",
        "~callbacks.progress_bar",
    )
    metrics = training.train_stages(cfg, tmp_path / "run")
    assert metrics["data"] == data
    expected = {"hdin": 1_982_946, "dronet": 1_475_042}[data]  # Keras-style, SPEC §2
    assert metrics["params/total"] == expected


def test_a_checkpoint_with_the_old_image_size_key_still_loads(compose_train, tmp_path) -> None:
    from mulvprl.checkpoints import load_trained

    metrics = training.train_stages(compose_train("debug=smoke"), tmp_path / "run")
    checkpoint = torch.load(metrics["checkpoints"]["head"], weights_only=True)
    checkpoint["mulvprl"]["config"]["data"]["image_size"] = [48, 64]
    old = tmp_path / "old.ckpt"
    torch.save(checkpoint, old)
    assert instantiate(load_trained(old).config.data).image_size == (48, 64)


def test_checkpoint_alone_rebuilds_the_trained_system(compose_train, tmp_path: Path) -> None:
    from mulvprl.checkpoints import load_trained

    cfg = compose_train("debug=smoke")
    metrics = training.train_stages(cfg, tmp_path / "run")
    trained = load_trained(metrics["checkpoints"]["head"])
    assert trained.stage == "head" and trained.config.system == "mulvprl"
    saved = torch.load(metrics["checkpoints"]["head"], weights_only=True)["state_dict"]
    for key, value in trained.module.state_dict().items():
        assert torch.equal(value, saved[key]), key
    frames = torch.rand(2, 4, 1, 48, 64)
    out = trained.module(frames)
    assert set(out) == {"steer", "coll"} and out["steer"].shape == (2,)
