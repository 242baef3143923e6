"""L_MulSL = masked MSE + β·masked BCE, with DroNet hard mining, against per-sample loops."""

import math

import pytest
import torch

from mulvprl.errors import MulvprlError
from mulvprl.losses import BetaSchedule, HardMining, MulSLLoss, hard_mining_k, mulsl_loss


def batch(seed=0, n=10):
    g = torch.Generator().manual_seed(seed)
    task = torch.tensor([0, 1] * (n // 2))[torch.randperm(n, generator=g)]
    labels = torch.where(
        task == 0,
        torch.rand(n, generator=g, dtype=torch.float64) * 2 - 1,
        (torch.rand(n, generator=g) > 0.5).double(),
    )
    steer = torch.randn(n, 1, generator=g, dtype=torch.float64, requires_grad=True)
    coll = torch.randn(n, 1, generator=g, dtype=torch.float64, requires_grad=True)
    return steer, coll, labels, task


def loop_terms(steer, coll, labels, task, k_steer=None, k_coll=None):
    mse, bce = [], []
    for i in range(len(labels)):
        if task[i] == 0:
            mse.append((steer[i, 0] - labels[i]) ** 2)
        else:
            p = 1 / (1 + torch.exp(-coll[i, 0]))
            bce.append(-(labels[i] * torch.log(p) + (1 - labels[i]) * torch.log(1 - p)))

    def reduce(vals, k):
        if k is None:
            return sum(vals) / len(vals)
        # DroNet divides the sum of the top min(k, n) by k.
        return sum(sorted(vals, key=lambda v: v.item(), reverse=True)[: min(k, len(vals))]) / k

    return reduce(mse, k_steer), reduce(bce, k_coll)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_loop_with_and_without_hard_mining(seed):
    steer, coll, labels, task = batch(seed)
    for k_steer, k_coll in [(None, None), (3, 2), (100, 1)]:
        out = mulsl_loss(steer, coll, labels, task, 0.7, k_steer, k_coll)
        mse, bce = loop_terms(steer, coll, labels, task, k_steer, k_coll)
        torch.testing.assert_close(out["mse"], mse)
        torch.testing.assert_close(out["bce"], bce)
        torch.testing.assert_close(out["loss"], mse + 0.7 * bce)
        g_fast = torch.autograd.grad(out["loss"], (steer, coll))
        g_loop = torch.autograd.grad(mse + 0.7 * bce, (steer, coll))
        for a, b in zip(g_fast, g_loop, strict=True):
            torch.testing.assert_close(a, b)


def test_hard_mining_keeps_only_the_largest_errors():
    task = torch.zeros(5, dtype=torch.int64)
    labels = torch.zeros(5)
    steer = torch.tensor([0.1, 3.0, -0.2, -2.0, 0.0], requires_grad=True)
    out = mulsl_loss(steer, None, labels, task, 1.0, k_steer=2)
    assert out["mse"].item() == pytest.approx((9.0 + 4.0) / 2)
    (grad,) = torch.autograd.grad(out["loss"], steer)
    assert torch.equal(grad != 0, torch.tensor([False, True, False, True, False]))


def test_terms_only_see_their_own_task():
    # A huge steering error on a collision sample and a confident wrong logit on a steering
    # sample must not leak into the other term.
    task = torch.tensor([0, 1])
    labels = torch.tensor([0.5, 1.0])
    steer = torch.tensor([0.5, 100.0])
    coll = torch.tensor([-100.0, 100.0])
    out = mulsl_loss(steer, coll, labels, task, 1.0)
    assert out["mse"].item() == 0.0
    assert out["bce"].item() == pytest.approx(0.0, abs=1e-6)


def test_absent_task_gives_zero_with_grad_and_missing_head_drops_its_key():
    steer = torch.randn(4, requires_grad=True)
    coll = torch.randn(4, requires_grad=True)
    labels = torch.rand(4)
    task = torch.zeros(4, dtype=torch.int64)
    out = mulsl_loss(steer, coll, labels, task, 0.5, k_coll=5)
    assert out["bce"].item() == 0.0 and out["bce"].grad_fn is not None
    torch.testing.assert_close(out["loss"], out["mse"])
    steer_only = mulsl_loss(steer, None, labels, task, 0.5)
    assert set(steer_only) == {"loss", "mse"}
    coll_only = mulsl_loss(
        None, coll, (labels > 0.5).float(), torch.ones(4, dtype=torch.int64), 1.0
    )
    assert set(coll_only) == {"loss", "bce"}
    torch.testing.assert_close(coll_only["loss"], coll_only["bce"])
    with pytest.raises(ValueError):
        mulsl_loss(None, None, labels, task, 1.0)


def test_module_applies_beta_schedule_and_hard_mining_by_epoch():
    steer, coll, labels, task = batch(3, n=40)
    loss = MulSLLoss(beta=BetaSchedule(decay=0.1, epoch0=10), hard_mining=HardMining())
    out = loss(steer, coll, labels, task, epoch=60)
    beta = 1 - math.exp(-5)
    # Epoch 60 trains with the k DroNet set at the end of epoch 59.
    mse, bce = loop_terms(
        steer, coll, labels, task, hard_mining_k(59, 40, 10), hard_mining_k(59, 40, 5)
    )
    torch.testing.assert_close(out["loss"], mse + beta * bce)
    assert loss.collision_weight(60, both_tasks=True) == pytest.approx(beta)
    assert out["beta"].item() == pytest.approx(beta)  # the weight applied, logged as train/beta
    early = loss(steer, coll, labels, task, epoch=0)
    torch.testing.assert_close(early["loss"], early["mse"])
    plain = MulSLLoss()(steer, coll, labels, task, epoch=60)
    mse, bce = loop_terms(steer, coll, labels, task)
    torch.testing.assert_close(plain["loss"], mse + bce)


def test_module_trains_a_single_head_at_weight_one():
    steer, coll, labels, task = batch(4, n=20)
    loss = MulSLLoss(beta=BetaSchedule(decay=0.1, epoch0=10))
    coll_only = loss(None, coll, labels, task, epoch=0)  # β(0) = 0 would erase the only term
    torch.testing.assert_close(coll_only["loss"], loop_terms(steer, coll, labels, task)[1])
    assert loss.collision_weight(0, both_tasks=False) == 1.0
    assert coll_only["beta"].item() == 1.0


def test_hard_mining_k_floors_per_term():
    assert HardMining().k(0, 32) == (32, 32)
    assert HardMining(mse_floor=10, bce_floor=5).k(1000, 32) == (10, 5)
    with pytest.raises(MulvprlError, match="bce_floor"):
        HardMining(bce_floor=0)
