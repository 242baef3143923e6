"""The parts the baselines added: views, label sequences, contrastive encoders, probe heads."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from shared import TINY_SIZE, compose_config
from torch import nn

from mulvprl.datamodules import Preprocess, SequenceDataset, open_frame_cache, read_split
from mulvprl.errors import MulvprlError
from mulvprl.lightning_modules import ImitationStage, SupervisedStage, TwoViewStage
from mulvprl.models import (
    ContrastiveEncoder,
    DeepExplorerHead,
    DeepExplorerNet,
    FrameSequenceEncoder,
    GRUTemporal,
    KerasLinear,
    LastFrame,
    MulVPRLEncoder,
    PilotNet,
    ProspectiveBackbone,
    TaskHeads,
    ViewAugment,
)
from mulvprl.tasks import COLL, STEER


def test_views_share_one_transform_across_the_frames_of_a_sequence() -> None:
    frame = torch.rand(3, 1, 1, 24, 32)
    frames = frame.expand(3, 4, 1, 24, 32).contiguous()
    views = ViewAugment()(frames, torch.Generator().manual_seed(0))
    assert views.shape == frames.shape
    assert views.min() >= 0.0 and views.max() <= 1.0
    for t in range(1, 4):
        torch.testing.assert_close(views[:, t], views[:, 0])
    assert not torch.allclose(views[0, 0], frames[0, 0], atol=1e-3)
    again = ViewAugment()(frames, torch.Generator().manual_seed(0))
    torch.testing.assert_close(views, again)


def test_views_without_amplitude_are_the_input() -> None:
    frames = torch.rand(2, 3, 1, 16, 20)
    same = ViewAugment(shift=0.0, rotation=0.0, brightness=0.0, contrast=0.0)(frames)
    torch.testing.assert_close(same, frames, atol=1e-5, rtol=0)


def test_a_pure_shift_moves_the_image() -> None:
    frames = torch.zeros(1, 1, 1, 8, 8)
    frames[..., 4] = 1.0  # a vertical line at column 4
    augment = ViewAugment(shift=0.25, rotation=0.0, brightness=0.0, contrast=0.0)
    generator = torch.Generator().manual_seed(1)
    u = torch.rand(1, 5, generator=torch.Generator().manual_seed(1)) * 2 - 1
    moved = augment(frames, generator)[0, 0, 0]
    column = int(moved.sum(0).argmax())
    # grid_sample reads the input at x + 2·shift·u (normalised), i.e. the line moves by −shift·u·W.
    assert column == round(4 - 0.25 * float(u[0, 1]) * 8)


def test_dronet_augments_its_training_frames_as_its_code() -> None:
    """DroNet's cnn.py: rotation_range=0.2 (degrees), width/height_shift_range=0.2 (fractions)."""
    cfg = compose_config("experiment=dronet_sl", "data=dronet", "data.root=/x")
    augment = instantiate(cfg.stages.train.module.augment)
    assert (augment.shift, augment.rotation, augment.brightness, augment.contrast) == (
        0.2,
        0.2,
        0.0,
        0.0,
    )
    u = torch.rand(20_000, 5, generator=torch.Generator().manual_seed(0)) * 2 - 1
    theta = augment.affine(u)
    degrees = torch.rad2deg(torch.atan2(theta[:, 1, 0], theta[:, 0, 0])).abs()
    shifts = (theta[:, :, 2] / 2).abs()  # fractions of the width and height
    assert 0.199 < degrees.max() <= 0.2 + 1e-6 and 0.199 < shifts.max() <= 0.2 + 1e-6
    # Applied: a vertical line at column 100 of a 200-wide frame moves by at most 20 % = 40 px.
    frames = torch.zeros(400, 1, 1, 40, 200)
    frames[..., 100] = 1.0
    columns = augment(frames, torch.Generator().manual_seed(1))[:, 0, 0].sum(1).argmax(1)
    moved = (columns - 100).abs()
    assert 38 <= moved.max() <= 40 and (moved > 0).float().mean() > 0.9


class _MarkFrames(nn.Module):
    """An augmentation that adds 1 to every frame and counts its calls."""

    def __init__(self) -> None:
        super().__init__()
        self.calls = 0

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        self.calls += 1
        return frames + 1.0


def test_supervised_augmentation_applies_to_training_batches_only() -> None:
    backbone = FrameSequenceEncoder(nn.Flatten(), LastFrame(6))
    heads = TaskHeads(6, ("steer",))
    augment = _MarkFrames()
    stage = SupervisedStage(
        backbone, heads, torch.optim.Adam, freeze_backbone=False, augment=augment
    )
    frames = torch.rand(4, 1, 1, 2, 3)
    batch = {"frames": frames, "label": torch.zeros(4), "task": torch.zeros(4, dtype=torch.long)}
    expected = heads(backbone(frames + 1.0))["steer"].square().mean()
    torch.testing.assert_close(stage.train().training_loss(batch)["mse"], expected)
    assert augment.calls == 1
    stage.eval()
    stage.validation_step(batch, 0)
    stage.test_step(batch, 0)
    torch.testing.assert_close(stage(frames)["steer"], heads(backbone(frames))["steer"])
    plain = heads(backbone(frames))["steer"].square().mean()
    torch.testing.assert_close(stage.training_loss(batch)["mse"], plain)
    assert augment.calls == 1
    with pytest.raises(MulvprlError, match="augment: cached features of a frozen backbone"):
        SupervisedStage(backbone, heads, torch.optim.Adam, augment=augment)


def test_imitation_stage_trains_deepexplorers_four_terms() -> None:
    """Against a loop over DeepExplorer's terms for T = 3 observed frames (2 consecutive pairs)."""
    torch.manual_seed(0)
    encoder = nn.Sequential(nn.Flatten(), nn.Linear(6, 4))
    network = DeepExplorerNet(encoder, GRUTemporal(4, 5), nn.Linear(5, 4), DeepExplorerHead(4, 3))
    stage = ImitationStage(network, optimizer=torch.optim.Adam).eval()  # BN: running stats
    frames, future = torch.rand(4, 3, 1, 2, 3), torch.rand(4, 1, 2, 3)
    task = torch.tensor([STEER, STEER, COLL, STEER])
    batch = {
        "frames": frames,
        "future": future,
        "label": torch.rand(4),
        "label_seq": torch.rand(4, 3),
        "task": task,
    }
    out = stage.training_loss(batch)
    with torch.no_grad():
        z = encoder(frames.flatten(0, 1)).unflatten(0, (4, 3))
        predicted = network.predictor(network.temporal.gru(z)[0])  # z' of frames 1, 2 and t+n
        head = network.head
        steer = [r for r in range(4) if task[r] == STEER]
        mse = [(head(z[r, -1:], predicted[r, -1:]) - batch["label"][r]) ** 2 for r in steer]
        step_mse = [
            (head(z[r, i : i + 1], z[r, i + 1 : i + 2]) - batch["label_seq"][r, i]) ** 2
            for r in steer
            for i in range(2)
        ]
        step_feature = ((predicted[:, :2] - z[:, 1:]) ** 2).mean()
        feature = ((predicted[:, -1] - encoder(future)) ** 2).mean()
    torch.testing.assert_close(out["mse"], torch.stack(mse).mean())
    torch.testing.assert_close(out["step_mse"], torch.stack(step_mse).mean())
    torch.testing.assert_close(out["step_feature"], step_feature)
    torch.testing.assert_close(out["feature"], feature)
    expected = out["mse"] + out["step_mse"] + out["step_feature"] + out["feature"]
    torch.testing.assert_close(out["loss"], expected)
    # The policy is the same prediction from the state after the last observed frame.
    torch.testing.assert_close(stage(frames)["steer"], head(z[:, -1], predicted[:, -1]))


def test_imitation_stage_loads_what_was_saved_under_its_old_name() -> None:
    """Run configs before the rename say `network:`, their weights `network.*`."""
    torch.manual_seed(0)
    encoder = nn.Sequential(nn.Flatten(), nn.Linear(6, 4))
    network = DeepExplorerNet(encoder, GRUTemporal(4, 5), nn.Linear(5, 4), DeepExplorerHead(4, 3))
    with pytest.warns(DeprecationWarning, match="backbone"):
        old = ImitationStage(network=network, optimizer=torch.optim.Adam)
    assert old.backbone is network
    saved = {k.replace("backbone.", "network.", 1): v for k, v in old.state_dict().items()}
    assert any(k.startswith("network.") for k in saved)
    torch.manual_seed(1)
    fresh = DeepExplorerNet(
        nn.Sequential(nn.Flatten(), nn.Linear(6, 4)),
        GRUTemporal(4, 5),
        nn.Linear(5, 4),
        DeepExplorerHead(4, 3),
    )
    stage = ImitationStage(fresh, optimizer=torch.optim.Adam)
    stage.load_state_dict(saved, strict=True)
    for key, value in old.state_dict().items():
        assert torch.equal(stage.state_dict()[key], value), key


def test_the_training_step_logs_every_part_of_the_loss(monkeypatch) -> None:
    """One training step for all stages: what the loss returns, β included, is logged."""
    stage = TwoViewStage(
        ContrastiveEncoder(
            FrameSequenceEncoder(PilotNet((48, 64)), LastFrame(None)), {"z": nn.Identity()}
        ),
        ViewAugment(),
        torch.optim.Adam,
        loss=lambda a, b, labels: {"loss": a["z"].sum(), "beta": torch.tensor(0.5)},
    )
    logged, options = {}, []

    def log_dict(values, **kw):
        logged.update(values)
        options.append(kw)

    monkeypatch.setattr(stage, "log_dict", log_dict)
    monkeypatch.setattr(stage, "log", lambda name, value, **kw: log_dict({name: value}, **kw))
    batch = {
        "frames": torch.rand(3, 1, 1, 48, 64),
        "task": torch.tensor([0, 1, 0]),
        "label": torch.rand(3),
    }
    loss = stage.training_step(batch, 0)
    assert sorted(logged) == ["train/beta", "train/loss"]
    assert all(kw["batch_size"] == 3 for kw in options)
    assert [kw.get("prog_bar", False) for kw in options].count(True) == 1  # the loss on the bar
    assert logged["train/beta"].item() == 0.5
    torch.testing.assert_close(loss, logged["train/loss"])
    one = {k: v[1:2] for k, v in batch.items()}
    assert stage.training_step(one, 1) is None  # fewer than two steering sequences: skipped


def test_label_seq_holds_the_labels_of_the_observed_frames(tiny_sim_root: Path, tmp_path) -> None:
    trajectories = read_split(tiny_sim_root, "training")
    cache = open_frame_cache(trajectories, Preprocess(*TINY_SIZE), tmp_path, tiny_sim_root)
    ds = SequenceDataset(cache, trajectories, history=2, step=2, future=False, mirror=True)
    batch = ds.__getitems__(list(range(len(ds))))
    seq = batch["label_seq"].numpy()
    assert seq.shape == (len(ds), 3)
    np.testing.assert_array_equal(seq[:, -1], batch["label"].numpy())
    for i in range(0, len(ds), 7):
        traj = trajectories[int(batch["experiment"][i])]
        t = int(batch["index"][i])
        expected = traj.labels[[t - 4, t - 2, t]].astype(np.float32)
        if bool(batch["mirrored"][i]) and traj.task == STEER:
            expected = -expected
        np.testing.assert_array_equal(seq[i], expected)


def test_a_null_projector_is_dropped() -> None:
    backbone = ProspectiveBackbone(
        MulVPRLEncoder((40, 48)), GRUTemporal(), {"steer": KerasLinear(256, 128), "coll": None}
    )
    assert backbone.tasks == ("steer",)


def test_contrastive_encoder_projects_and_exposes_its_state() -> None:
    encoder = FrameSequenceEncoder(PilotNet((48, 64)), LastFrame(None))
    assert encoder.out_dim == 10
    net = ContrastiveEncoder(encoder, {"a": nn.Linear(10, 6), "b": nn.Identity()}).eval()
    frames = torch.rand(3, 1, 1, 48, 64)
    out = net(frames)
    assert out["a"].shape == (3, 6) and out["b"].shape == (3, 10)
    torch.testing.assert_close(out["a"].norm(dim=1), torch.ones(3))
    torch.testing.assert_close(out["b"], nn.functional.normalize(net.state(frames), dim=1))


def test_probe_heads_are_sized_from_the_backbone_and_read_its_state() -> None:
    encoder = ContrastiveEncoder(
        FrameSequenceEncoder(PilotNet((48, 64)), LastFrame(None)), {"steer": nn.Linear(10, 4)}
    )
    stage = SupervisedStage(
        encoder,
        lambda in_dim: TaskHeads(in_dim, ("steer",)),
        optimizer=torch.optim.Adam,
        head_input="state",
    ).eval()
    frames = torch.rand(2, 1, 1, 48, 64)
    expected = stage.heads.heads["steer"](encoder.state(frames)).squeeze(-1)
    torch.testing.assert_close(stage(frames)["steer"], expected)
    assert not any(p.requires_grad for p in stage.backbone.parameters())


def test_two_view_stage_symmetrises_its_loss() -> None:
    def asymmetric(a, b, labels):
        return {"loss": (a["z"] * 2 - b["z"]).sum()}

    encoder = ContrastiveEncoder(
        FrameSequenceEncoder(PilotNet((48, 64)), LastFrame(None)), {"z": nn.Identity()}
    )
    stage = TwoViewStage(encoder, ViewAugment(), torch.optim.Adam, loss=asymmetric)
    batch = {
        "frames": torch.rand(4, 1, 1, 48, 64),
        "task": torch.tensor([0, 1, 0, 0]),
        "label": torch.rand(4),
    }
    # (2a - b + 2b - a) / 2 = (a + b) / 2 over the three steering sequences.
    stage.eval()
    parts = stage.training_loss(batch, torch.Generator().manual_seed(0))
    steer = batch["frames"][batch["task"] == 0]
    views = stage.augment(torch.cat([steer, steer]), torch.Generator().manual_seed(0))
    z = encoder(views)["z"]
    torch.testing.assert_close(parts["loss"], z.sum() / 2)
    one = {k: v[1:2] for k, v in batch.items()}
    assert stage.training_loss(one) is None


@pytest.mark.parametrize("size", [(44, 60), (40, 40)])
def test_pilotnet_needs_45_pixels(size) -> None:
    from mulvprl.errors import MulvprlError

    with pytest.raises(MulvprlError, match="45"):
        PilotNet(size)
