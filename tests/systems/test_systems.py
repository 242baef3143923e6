"""Every system of SPEC §3 as an experiment: composition, parameter counts, forward shapes, a
few training steps that lower its loss, and the whole smoke pipeline writing metrics.json."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from shared import TINY_SIZE, compose_config
from systems_table import SYSTEMS, TINY_OVERRIDES

from mulvprl import training
from mulvprl.control import StreamingPolicy
from mulvprl.datamodules import frames_record, read_split
from mulvprl.models import count_parameters

STEER_KEYS = ("test/steer_rmse", "test/steer_eva", "test/steer_acc_0.05", "test/steer_acc_0.1")
COLL_KEYS = ("test/coll_acc", "test/coll_f1", "test/coll_precision", "test/coll_recall")


def final_module(name: str, *overrides: str):
    cfg = compose_config(f"experiment={name}", "data.root=/nonexistent", *overrides)
    return cfg, instantiate(cfg.stages[list(cfg.stages)[-1]].module)


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_composition_and_params_at_hdin_resolution(name: str) -> None:
    system = SYSTEMS[name]
    cfg, module = final_module(name, "data=hdin")
    assert cfg.system == name
    assert tuple(cfg.stages) == system.stages
    assert cfg.data.history + 1 == system.frames
    assert module.metrics.tasks == system.tasks
    frames = torch.rand(2, system.frames, 1, 244, 324)
    out = module.eval()(frames)
    assert set(out) == set(system.tasks)
    assert all(v.shape == (2,) for v in out.values())
    if system.paper_params is not None:
        assert count_parameters(module) == pytest.approx(system.paper_params, rel=0.10)


@pytest.mark.parametrize(
    ("overrides", "size"),
    [
        (("data=hdin",), [244, 324]),
        (("data=dronet",), [200, 200]),  # the 200x200 crop of 320x240
        (("data=sim", "data.width=64", "data.height=48"), [48, 64]),
    ],
)
def test_networks_are_built_for_the_data_configs_frames(overrides, size: list[int]) -> None:
    cfg = compose_config("experiment=mulvprl", "data.root=/x", *overrides)
    assert list(cfg.backbone.encoder.input_size) == size
    assert list(instantiate(cfg.data).image_size) == size


def test_dronet_matches_its_keras_model_at_200x200() -> None:
    _, module = final_module("dronet_sl", "data=dronet")
    assert count_parameters(module) == 321_634


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_every_system_streams_or_says_it_cannot(name: str, caplog) -> None:
    """Streaming equals re-encoding the window; only whole-window encoders re-encode."""
    size = TINY_SIZE[::-1]
    cfg, module = final_module(name, f"data.width={size[1]}", f"data.height={size[0]}")
    window = {"history": cfg.data.history, "step": cfg.data.step}
    with caplog.at_level(logging.INFO, logger="mulvprl"):
        policy = StreamingPolicy(module, size, **window)
    assert "defines no stream_parts" not in caplog.text
    assert "do not reproduce forward" not in caplog.text
    assert policy.streaming is SYSTEMS[name].streams
    reencode = StreamingPolicy(module, size, **window, streaming=False)
    video = np.random.default_rng(0).integers(0, 256, (policy.span + 2, *size), dtype=np.uint8)
    for frame in video:
        got, ref = policy(frame), reencode(frame)
        assert got.steer == pytest.approx(ref.steer, abs=1e-5)
        assert (got.coll_prob is None) is (ref.coll_prob is None)
        if ref.coll_prob is not None:
            assert got.coll_prob == pytest.approx(ref.coll_prob, abs=1e-5)


@pytest.mark.parametrize("data", ["hdin", "dronet", "sim"])
def test_dataset_hyperparameters_are_selected_and_overridable(data: str) -> None:
    cfg = compose_config("experiment=dronet_sl", f"data={data}", "data.root=/x")
    assert cfg.hp == cfg.hparams[data]
    tweaked = compose_config(
        "experiment=dronet_sl", f"data={data}", "data.root=/x", f"hparams.{data}.train.lr=0.5"
    )
    assert tweaked.stages.train.module.optimizer.lr == 0.5
    if data != "sim":
        # DroNet's own schedule, not MulVPRL's Table 1.
        assert cfg.stages.train.module.loss.beta.decay == pytest.approx(0.1)
        assert cfg.stages.train.trainer.max_epochs == 100


@pytest.mark.parametrize("data", ["hdin", "dronet", "sim"])
@pytest.mark.parametrize("name", ["deepexplorer_sil", "deepexplorer_mulvprl"])
def test_deepexplorer_trains_with_its_sources_optimiser(name: str, data: str) -> None:
    """DeepExplorer's train_explorer.py: Adam(5e-4, betas (0.9, 0.999), amsgrad, no weight
    decay), StepLR(step 40, γ 0.5) once per epoch."""
    _, module = final_module(name, f"data={data}")
    config = module.configure_optimizers()
    optimizer, schedule = config["optimizer"], config["lr_scheduler"]
    assert type(optimizer) is torch.optim.Adam
    for group in optimizer.param_groups:
        assert (group["lr"], group["betas"], group["amsgrad"]) == (5e-4, (0.9, 0.999), True)
        assert group["weight_decay"] == 0
    assert schedule["interval"] == "epoch"
    scheduler = schedule["scheduler"]
    assert type(scheduler) is torch.optim.lr_scheduler.StepLR
    lrs = []
    for _ in range(81):
        lrs.append(optimizer.param_groups[0]["lr"])
        optimizer.step()
        scheduler.step()
    assert (lrs[39], lrs[40], lrs[79], lrs[80]) == (5e-4, 2.5e-4, 2.5e-4, 1.25e-4)


def _tiny_batch(cfg, size: int) -> dict[str, torch.Tensor]:
    datamodule = instantiate(cfg.data, batch_size=size)
    datamodule.setup("fit")
    batch = next(iter(datamodule.train_dataloader()))
    return datamodule.on_after_batch_transfer(batch, 0)


def _loss(module, batch) -> torch.Tensor:
    torch.manual_seed(0)  # the same dropout masks and augmented views at every evaluation
    return module.training_loss(batch)["loss"]


# DeepExplorer's 10 ResNet18 frames per sample take half a minute here; deepexplorer_mulvprl
# checks the same stage module fast.
STAGES = [
    pytest.param(name, stage, marks=[pytest.mark.slow] if name == "deepexplorer_sil" else [])
    for name in sorted(SYSTEMS)
    for stage in SYSTEMS[name].stages
]


@pytest.mark.parametrize(("name", "stage"), STAGES)
def test_a_few_training_steps_lower_the_loss(compose_train, name: str, stage: str) -> None:
    cfg = compose_train(f"experiment={name}", *TINY_OVERRIDES.get(name, ()))
    batch = _tiny_batch(cfg, 12)
    torch.manual_seed(0)
    module = instantiate(cfg.stages[stage].module)
    optimizer = module.configure_optimizers()["optimizer"]
    before = _loss(module, batch).item()
    for _ in range(8):
        optimizer.zero_grad()
        _loss(module, batch).backward()
        optimizer.step()
    assert _loss(module, batch).item() < before


def _all_test_frames(root: Path) -> dict:
    """The scored-frames record of every labelled frame of the testing split, from the folder."""
    trajectories = read_split(root, "testing")
    return frames_record(
        [f"testing/{t.name}" for t in trajectories for _ in range(len(t))],
        np.concatenate([np.arange(len(t)) for t in trajectories]),
        np.concatenate([np.full(len(t), t.task) for t in trajectories]),
        np.concatenate([t.labels for t in trajectories]),
    )


COMMON_FRAMES_SYSTEMS = ("dronet_sl", "mulvprl", "deepexplorer_sil", "lstm3d_sl")
SCORED_KEYS = ("experiment", "index", "task")


def test_systems_are_scored_on_the_same_frames(compose_train, tiny_sim_root: Path) -> None:
    """Whatever the window (1, 4 + future, 10 + next frame), every test frame is scored once,
    with padded history and no future frame, and the fingerprint is the folder's."""
    expected = _all_test_frames(tiny_sim_root)
    scored = {}
    for name in COMMON_FRAMES_SYSTEMS:
        # No TINY_OVERRIDES: the test frames must not depend on the training windows' start.
        cfg = compose_train(f"experiment={name}")
        datamodule = instantiate(cfg.data)
        batches = [datamodule.on_after_batch_transfer(b, 0) for b in datamodule.test_dataloader()]
        assert all("future" not in b for b in batches)
        assert batches[0]["frames"].shape[1] == SYSTEMS[name].frames
        columns = [torch.cat([b[k] for b in batches]).tolist() for k in SCORED_KEYS]
        scored[name] = list(zip(*columns, strict=True))
        assert datamodule.scored_frames("testing") == expected, name
        module = instantiate(cfg.stages[list(cfg.stages)[-1]].module).eval()
        with torch.no_grad():
            out = module(batches[0]["frames"])
        assert all(v.shape == (len(batches[0]["label"]),) for v in out.values())
    first = scored[COMMON_FRAMES_SYSTEMS[0]]
    assert len(first) == expected["frames_steer"] + expected["frames_coll"]
    assert all(frames == first for frames in scored.values())


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_smoke_pipeline_writes_metrics(compose_train, tmp_path: Path, name: str) -> None:
    system = SYSTEMS[name]
    # Every test batch: the first two could hold one task only.
    overrides = ("debug=smoke", "trainer.limit_test_batches=1.0", *TINY_OVERRIDES.get(name, ()))
    cfg = compose_train(f"experiment={name}", *overrides)
    run_dir = tmp_path / "run"
    metrics = training.train_stages(cfg, run_dir)
    assert json.loads((run_dir / "metrics.json").read_text()) == metrics
    assert metrics["system"] == name
    assert metrics["params/total"] >= metrics["params/trainable"] > 0
    assert set(metrics["checkpoints"]) == set(system.stages)
    for key in STEER_KEYS:
        assert (key in metrics) == ("steer" in system.tasks), key
    for key in COLL_KEYS:
        assert (key in metrics) == ("coll" in system.tasks), key
    # Every system is scored on every frame of the same test folder.
    expected = _all_test_frames(Path(cfg.data.root))
    assert {k: metrics[f"test/{k}"] for k in expected} == expected


# The HDIN and DroNet configs on a folder in their layout (the tiny simulator dataset, at its own
# size: DroNet's 320×240 crop would not fit a 64×48 frame).
LAYOUTS = {"hdin": (), "dronet": ("data.crop=null",)}


@pytest.mark.slow
@pytest.mark.parametrize("data", sorted(LAYOUTS))
@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_smoke_pipeline_on_dataset_layouts(compose_train, tmp_path: Path, name, data) -> None:
    overrides = (f"data={data}", "debug=smoke", *LAYOUTS[data], *TINY_OVERRIDES.get(name, ()))
    metrics = training.train_stages(
        compose_train(f"experiment={name}", *overrides), tmp_path / "run"
    )
    assert metrics["data"] == data
    assert metrics["params/total"] > 0
