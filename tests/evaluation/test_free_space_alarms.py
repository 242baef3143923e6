"""The collision head's false alarms on free steering frames (test/coll_false_alarm_free): the share
of steering frames with more than 2 m free ahead, at their recorded pose in the rebuilt world,
that p_coll >= 0.5 calls a collision. A scripted policy sets p_coll frame by frame."""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

import lightning.pytorch as pl
import numpy as np
import pytest
import torch
from shared import TINY_SIZE

from mulvprl.datamodules import NavigationDataModule
from mulvprl.evaluation import evaluate
from mulvprl.lightning_modules import PolicyStage
from mulvprl.metrics import FREE_AHEAD_M, NavigationMetrics
from mulvprl.sim import distance_ahead, named_world
from mulvprl.tasks import COLL, STEER

FREE_KEYS = ("coll_false_alarm_free", "coll_p_free_mean", "coll_free_frames")


class ScriptedCollision(PolicyStage):
    """Steering 0 and, frame after frame in loader order, the collision probabilities given."""

    def __init__(self, probs: np.ndarray) -> None:
        super().__init__(tasks=("steer", "coll"), optimizer=torch.optim.Adam)
        logits = torch.logit(torch.as_tensor(probs, dtype=torch.float64)).float()
        self.register_buffer("logits", logits)
        self.cursor = 0

    def forward(self, frames: torch.Tensor) -> dict[str, torch.Tensor]:
        n = len(frames)
        logits = self.logits[self.cursor : self.cursor + n]
        self.cursor += n
        return {"steer": torch.zeros(n, device=frames.device), "coll": logits.to(frames.device)}


def datamodule(root: Path, cache: Path, simulate: dict | None = None) -> NavigationDataModule:
    width, height = TINY_SIZE
    return NavigationDataModule(
        root=str(root),
        name="sim",
        width=width,
        height=height,
        history=3,
        step=2,
        future=False,
        batch_size=8,
        cache_dir=str(cache),
        simulate=simulate,
    )


def order_of(dm: NavigationDataModule, split: str) -> dict[str, np.ndarray]:
    batches = list(dm.float_batches(split))
    return {k: torch.cat([b[k] for b in batches]).numpy() for k in ("experiment", "index", "task")}


@pytest.fixture
def recording(tiny_sim_root: Path, tmp_path: Path) -> Path:
    """The tiny recording, with the even frames of testing/steer001 turned 90° to face the
    corridor's side wall (about 1.3 m away): steering frames that are not free space."""
    root = tmp_path / "tiny"
    shutil.copytree(tiny_sim_root, root)
    meta_path = root / "testing" / "steer001" / "meta.json"
    meta = json.loads(meta_path.read_text())
    pose = np.asarray(meta["pose"])
    pose[::2, 2] += np.pi / 2
    meta["pose"] = pose.tolist()
    meta_path.write_text(json.dumps(meta))
    return root


def scripted_probs(root: Path, order: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """p_coll per sample, and which samples are free steering frames (by the test's own reading
    of the poses): 0.9 on collision and turned frames, which must not count; on free frames
    0.2, 0.49, 0.5, 0.8 in turn (0.5 is an alarm, as for collision frames)."""
    names = sorted(p.name for p in (root / "testing").iterdir())
    free = np.zeros(len(order["task"]), dtype=bool)
    for e, name in enumerate(names):
        meta = json.loads((root / "testing" / name / "meta.json").read_text())
        ahead = distance_ahead(named_world(meta["world"]), np.asarray(meta["pose"]))
        rows = np.flatnonzero(order["experiment"] == e)
        free[rows] = (order["task"][rows] == STEER) & (ahead[order["index"][rows]] > FREE_AHEAD_M)
        if name == "steer001":  # the premise: turned frames face a wall, the others are free
            assert (ahead[::2] < FREE_AHEAD_M).all() and (ahead[1::2] > FREE_AHEAD_M).all()
    probs = np.full(len(free), 0.9)
    probs[free] = np.resize([0.2, 0.49, 0.5, 0.8], free.sum())
    return probs, free


def test_false_alarm_rate_is_the_share_of_free_steering_frames_called_collisions(
    recording: Path, tmp_path: Path
) -> None:
    dm = datamodule(recording, tmp_path / "cache")
    order = order_of(dm, "testing")
    probs, free = scripted_probs(recording, order)
    steering = order["task"] == STEER
    assert 0 < free.sum() < steering.sum()  # some steering frames are not free
    assert (order["task"] == COLL).any()

    metrics = evaluate(ScriptedCollision(probs), dm).metrics

    assert metrics["coll_free_frames"] == free.sum()
    expected = np.mean(probs[free] >= 0.5)
    assert metrics["coll_false_alarm_free"] == pytest.approx(expected, abs=1e-6)
    assert 0.0 < expected < 1.0
    assert metrics["coll_p_free_mean"] == pytest.approx(probs[free].mean(), abs=1e-6)


def test_the_training_apps_test_logs_the_same_numbers(recording: Path, tmp_path: Path) -> None:
    dm = datamodule(recording, tmp_path / "cache")
    probs, _ = scripted_probs(recording, order_of(dm, "testing"))
    evaluated = evaluate(ScriptedCollision(probs), dm).metrics
    trainer = pl.Trainer(
        accelerator="cpu", logger=False, enable_progress_bar=False, enable_model_summary=False
    )
    tested = trainer.test(ScriptedCollision(probs), datamodule=dm, verbose=False)[0]
    for key in FREE_KEYS:
        assert tested[f"test/{key}"] == evaluated[key], key


def test_absent_for_data_that_are_no_simulator_recording(
    recording: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    for i, meta in enumerate(sorted(recording.glob("*/*/meta.json"))):
        if i % 2:  # the layout of HDIN or DroNet: images and labels, and HDIN's own meta.json
            meta.write_text(json.dumps({"camera": "AI-deck", "fps": 10}))
        else:
            meta.unlink()
    dm = datamodule(recording, tmp_path / "cache")
    probs = np.full(len(order_of(dm, "testing")["task"]), 0.9)
    with caplog.at_level(logging.INFO):
        metrics = evaluate(ScriptedCollision(probs), dm).metrics
    assert "coll_acc" in metrics and "steer_rmse" in metrics
    assert not set(FREE_KEYS) & set(metrics)
    assert "false-alarm" not in caplog.text


def test_validation_worlds_are_drawn_again_from_the_recordings_options(
    tiny_sim_root: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    dm = datamodule(tiny_sim_root, tmp_path / "cache")  # options from its recording.json
    ahead = dm.distance_ahead("validation")
    assert ahead is not None
    assert [len(a) for a in ahead] == [len(t) for t in dm._split("validation")]
    n = len(order_of(dm, "validation")["task"])
    metrics = evaluate(ScriptedCollision(np.full(n, 0.7)), dm, "validation").metrics
    assert metrics["coll_false_alarm_free"] == 1.0
    assert metrics["coll_free_frames"] > 0

    older = tmp_path / "older"  # recorded before recording.json: options from `simulate`
    shutil.copytree(tiny_sim_root, older)
    (older / "recording.json").unlink()
    simulated = datamodule(older, tmp_path / "cache", {"scale": "tiny", "seed": 0})
    assert [a.tolist() for a in simulated.distance_ahead("validation")] == [
        a.tolist() for a in ahead
    ]
    unknown = datamodule(older, tmp_path / "cache")
    with caplog.at_level(logging.WARNING):
        assert unknown.distance_ahead("validation") is None
    assert "procedural worlds" in caplog.text
    assert unknown.distance_ahead("testing") is not None  # named worlds


def test_a_world_rebuilt_differently_from_the_recorded_one_gives_no_metric(
    recording: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    meta_path = recording / "testing" / "collision001" / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["distance_ahead"] = [d + 0.5 for d in meta["distance_ahead"]]  # another geometry
    meta_path.write_text(json.dumps(meta))
    dm = datamodule(recording, tmp_path / "cache")
    with caplog.at_level(logging.WARNING):
        assert dm.distance_ahead("testing") is None
    assert f"world {meta['world']!r} rebuilt is not the recorded one" in caplog.text


def test_a_split_with_poses_for_only_some_experiments_gives_no_metric(
    recording: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    (recording / "testing" / "steer002" / "meta.json").unlink()
    dm = datamodule(recording, tmp_path / "cache")
    with caplog.at_level(logging.WARNING):
        assert dm.distance_ahead("testing") is None
    assert "steer002/meta.json: no world and pose" in caplog.text


def test_metric_counts_only_steering_frames_beyond_two_metres() -> None:
    metrics = NavigationMetrics(("steer", "coll"), references=False)
    metrics.set_distance_ahead([np.array([5.0, 2.0, 2.01]), np.array([9.0, 9.0])])
    batch = {
        "label": torch.zeros(5),
        "task": torch.tensor([STEER, STEER, STEER, COLL, STEER]),
        "experiment": torch.tensor([0, 0, 0, 1, 1]),
        "index": torch.tensor([0, 1, 2, 0, 1]),
    }
    prob = torch.tensor([0.5, 0.9, 0.1, 0.9, 0.3])
    metrics.update({"steer": torch.zeros(5), "coll": torch.logit(prob)}, batch)
    values = metrics.compute()
    # free steering frames: 0 (5 m), 2 (2.01 m), 4 (9 m); frame 1 is at 2 m, frame 3 collision
    assert values["coll_free_frames"] == 3
    assert values["coll_false_alarm_free"] == pytest.approx(1 / 3)
    assert values["coll_p_free_mean"] == pytest.approx((0.5 + 0.1 + 0.3) / 3)
    metrics.set_distance_ahead(None)
    metrics.reset()
    metrics.update({"steer": torch.zeros(5), "coll": torch.logit(prob)}, batch)
    assert not set(FREE_KEYS) & set(metrics.compute())


def test_the_training_runs_metrics_json_has_it(trained_run: dict) -> None:
    on_disk = json.loads((trained_run["run_dir"] / "metrics.json").read_text())
    assert 0.0 <= on_disk["test/coll_false_alarm_free"] <= 1.0
    assert 0.0 < on_disk["test/coll_p_free_mean"] < 1.0
    assert on_disk["test/coll_free_frames"] > 0
