"""Each stage trains with the loss module its config gives it: the stage's training loss on a real
batch equals that module's value and the paper's formula, with the β schedule and hard mining of
the system's hyperparameters."""

from __future__ import annotations

import math

import pytest
import torch
from hydra.utils import instantiate

from mulvprl.lightning_modules import (
    ImitationStage,
    ProspectiveStage,
    SupervisedStage,
    TwoViewStage,
)
from mulvprl.losses import (
    ACOLoss,
    BetaSchedule,
    DeepExplorerLoss,
    HardMining,
    MulSLLoss,
    ProspectiveContrastiveLoss,
    hard_mining_k,
    mulsl_loss,
    supcon_loss,
    supcr_loss,
)
from mulvprl.tasks import STEER

EPOCH = 200
# β(200) = 1 − exp(−0.1·(200 − 190)) = 1 − 1/e: neither 0 nor 1.
BETA = ("hparams.sim.beta.decay=0.1", "hparams.sim.beta.epoch0=190")


def stage_and_batch(compose_train, monkeypatch, name: str, stage: str, *overrides: str):
    cfg = compose_train(f"experiment={name}", "data.batch_size=16", *overrides)
    datamodule = instantiate(cfg.data)
    datamodule.setup("fit")
    batch = datamodule.on_after_batch_transfer(next(iter(datamodule.train_dataloader())), 0)
    torch.manual_seed(0)
    module = instantiate(cfg.stages[stage].module).eval()
    monkeypatch.setattr(type(module), "current_epoch", property(lambda self: EPOCH))
    return module, batch


def test_prospective_stage_trains_with_its_loss_module(compose_train, monkeypatch) -> None:
    module, batch = stage_and_batch(compose_train, monkeypatch, "mulvprl", "contrastive", *BETA)
    assert isinstance(module, ProspectiveStage)
    assert isinstance(module.loss, ProspectiveContrastiveLoss)
    assert module.loss.beta == BetaSchedule(decay=0.1, epoch0=190)
    parts = module.training_loss(batch)

    projections, future = module.backbone.forward_with_future(batch["frames"], batch["future"])
    label, task = batch["label"], batch["task"]
    expected = module.loss(projections, future, label, task, EPOCH)
    torch.testing.assert_close(parts["loss"], expected["loss"], rtol=0, atol=0)
    steer, b = task == STEER, len(task)
    supcr = supcr_loss(projections["steer"][steer], future[steer], label[steer], 0.25, b)
    supcon = supcon_loss(projections["coll"][~steer], future[~steer], label[~steer], 0.25, b)
    torch.testing.assert_close(parts["loss"], supcr + (1 - math.exp(-1)) * supcon)
    assert parts["beta"].item() == pytest.approx(1 - math.exp(-1))
    # Validation weights both terms 1.
    torch.testing.assert_close(module.training_loss(batch, beta=1.0)["loss"], supcr + supcon)


def test_one_projector_trains_at_weight_one(compose_train, monkeypatch) -> None:
    module, batch = stage_and_batch(
        compose_train, monkeypatch, "mulvprl_no_reg_proj_reg_mlp", "contrastive", *BETA
    )
    parts = module.training_loss(batch)
    assert set(parts) == {"loss", "supcon", "beta"}
    torch.testing.assert_close(parts["loss"], parts["supcon"], rtol=0, atol=0)
    assert parts["beta"].item() == 1.0


@pytest.mark.parametrize(("name", "stage"), [("dronet_sl", "train"), ("mulvprl", "head")])
def test_supervised_stage_trains_with_its_loss_module(
    compose_train, monkeypatch, name: str, stage: str
) -> None:
    module, batch = stage_and_batch(compose_train, monkeypatch, name, stage, *BETA)
    assert isinstance(module, SupervisedStage)
    assert isinstance(module.loss, MulSLLoss)
    hard = name == "dronet_sl"  # only DroNet's hyperparameters turn hard mining on
    assert module.loss.hard_mining == (HardMining(mse_floor=10, bce_floor=5) if hard else None)
    parts = module.training_loss(batch)

    outputs = module(batch["frames"])
    label, task = batch["label"], batch["task"]
    expected = module.loss(outputs["steer"], outputs["coll"], label, task, EPOCH)
    torch.testing.assert_close(parts["loss"], expected["loss"], rtol=0, atol=0)
    b = len(task)
    # Epoch E trains with the k DroNet set at the end of epoch E − 1.
    k = (hard_mining_k(EPOCH - 1, b, 10), hard_mining_k(EPOCH - 1, b, 5)) if hard else (None, None)
    # The floors are reached by epoch 199; the BCE one is below the batch's collision samples, so
    # hard mining changes the value.
    assert not hard or (k == (10, 5) and int((task == 1).sum()) > 5)
    formula = mulsl_loss(outputs["steer"], outputs["coll"], label, task, 1 - math.exp(-1), *k)
    torch.testing.assert_close(parts["loss"], formula["loss"])
    assert parts["beta"].item() == pytest.approx(1 - math.exp(-1))


def test_steering_only_supervised_stage_has_no_beta(compose_train, monkeypatch) -> None:
    module, batch = stage_and_batch(compose_train, monkeypatch, "nvidia_cnn_sl", "train")
    assert module.loss.beta is None and module.loss.hard_mining is None
    parts = module.training_loss(batch)
    steer = batch["task"] == STEER
    error = module(batch["frames"])["steer"][steer] - batch["label"][steer]
    torch.testing.assert_close(parts["loss"], error.square().mean())


def test_two_view_stage_trains_with_its_loss_module(compose_train, monkeypatch) -> None:
    module, batch = stage_and_batch(compose_train, monkeypatch, "aco_cl", "contrastive")
    assert isinstance(module, TwoViewStage) and isinstance(module.loss, ACOLoss)
    assert (module.loss.temperature, module.loss.epsilon) == (0.2, 0.05)
    parts = module.training_loss(batch, torch.Generator().manual_seed(0))

    steer = batch["task"] == STEER
    frames = batch["frames"][steer]
    n = len(frames)
    views = module.backbone(
        module.augment(torch.cat([frames, frames]), torch.Generator().manual_seed(0))
    )
    a = {k: v[:n] for k, v in views.items()}
    b = {k: v[n:] for k, v in views.items()}
    labels = {"label": batch["label"][steer]}
    expected = (module.loss(a, b, labels)["loss"] + module.loss(b, a, labels)["loss"]) / 2
    torch.testing.assert_close(parts["loss"], expected, rtol=0, atol=0)


def test_imitation_stage_trains_with_its_loss_module(compose_train, monkeypatch) -> None:
    module, batch = stage_and_batch(compose_train, monkeypatch, "deepexplorer_mulvprl", "train")
    assert isinstance(module, ImitationStage) and isinstance(module.loss, DeepExplorerLoss)
    parts = module.training_loss(batch)

    out = module.backbone(batch["frames"], batch["future"])
    steer = batch["task"] == STEER
    step_labels = batch["label_seq"][steer, :-1]
    expected = module.loss(
        out["steer"][steer],
        batch["label"][steer],
        out["step_steer"][steer],
        step_labels,
        out["step_predicted"],
        out["step_observed"],
        out["predicted"],
        out["future"],
    )
    torch.testing.assert_close(parts["loss"], expected["loss"], rtol=0, atol=0)
    mse = (out["steer"][steer] - batch["label"][steer]).square().mean()
    step_mse = (out["step_steer"][steer] - step_labels).square().mean()
    step_feature = (out["step_predicted"] - out["step_observed"]).square().mean()
    feature = (out["predicted"] - out["future"]).square().mean()
    torch.testing.assert_close(parts["loss"], step_mse + step_feature + mse + feature)
