"""SupCR and SupCon against direct loops over the paper's equations (SPEC §2)."""

import math

import pytest
import torch
import torch.nn.functional as F
from reference_losses import supcon_loss_reference, supcr_loss_reference

from mulvprl.errors import MulvprlError
from mulvprl.losses import BetaSchedule, ProspectiveContrastiveLoss, supcon_loss, supcr_loss

TAU = 0.25


def supcr_loop(p, f, y, tau, batch_size=None):
    """Triple loop over i, j, k of Eq. (8)/(11) with the −log."""
    n = p.shape[0]
    total = p.new_zeros(())
    for i in range(n):
        for j in range(n):
            s_ij = p[i] @ f[j] / tau
            den = sum(
                torch.exp(p[i] @ f[k] / tau)
                for k in range(n)
                if abs(float(y[i] - y[k])) >= abs(float(y[i] - y[j]))
            )
            total = total - torch.log(torch.exp(s_ij) / den)
    return total / ((batch_size or n) * n)


def supcon_loop(p, f, y, tau, batch_size=None):
    """Double loop (plus the denominator sum) over Eq. (14)."""
    n = p.shape[0]
    total = p.new_zeros(())
    for i in range(n):
        positives = [j for j in range(n) if float(y[j]) == float(y[i])]
        den = sum(torch.exp(p[i] @ f[k] / tau) for k in range(n))
        anchor = sum(-torch.log(torch.exp(p[i] @ f[j] / tau) / den) for j in positives)
        total = total + anchor / len(positives)
    return total / (batch_size or n)


def embeddings(n, d=8, seed=0, dtype=torch.float64):
    g = torch.Generator().manual_seed(seed)
    p = F.normalize(torch.randn(n, d, generator=g, dtype=dtype), dim=1)
    f = F.normalize(torch.randn(n, d, generator=g, dtype=dtype), dim=1)
    return p.requires_grad_(), f.requires_grad_()


def steer_labels(n, seed=0, ties=True):
    g = torch.Generator().manual_seed(seed + 100)
    y = torch.rand(n, generator=g, dtype=torch.float64) * 2 - 1
    if ties:  # a few exact repeats and a symmetric pair: equal distances from several anchors
        y = torch.round(y * 4) / 4
    return y


def grads(loss, *xs):
    return torch.autograd.grad(loss, xs)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("ties", [True, False])
def test_supcr_matches_loop_value_and_gradients(seed, ties):
    p, f = embeddings(7, seed=seed)
    y = steer_labels(7, seed=seed, ties=ties)
    fast, slow = supcr_loss(p, f, y, TAU), supcr_loop(p, f, y, TAU)
    torch.testing.assert_close(fast, slow)
    for g_fast, g_slow in zip(grads(fast, p, f), grads(slow, p, f), strict=True):
        torch.testing.assert_close(g_fast, g_slow)
        assert g_fast.abs().sum() > 0


def test_supcr_ties_include_every_equal_distance():
    # y = [0, 1, -1, 1]: from anchor 0 the distances are [0, 1, 1, 1], all three tie.
    p, f = embeddings(4, seed=3)
    y = torch.tensor([0.0, 1.0, -1.0, 1.0], dtype=torch.float64)
    torch.testing.assert_close(supcr_loss(p, f, y, TAU), supcr_loop(p, f, y, TAU))


@pytest.mark.parametrize("seed", [0, 4])
def test_supcon_matches_loop_value_and_gradients(seed):
    p, f = embeddings(7, seed=seed)
    y = torch.tensor([0, 1, 1, 0, 1, 0, 0], dtype=torch.float64)
    fast, slow = supcon_loss(p, f, y, TAU), supcon_loop(p, f, y, TAU)
    torch.testing.assert_close(fast, slow)
    for g_fast, g_slow in zip(grads(fast, p, f), grads(slow, p, f), strict=True):
        torch.testing.assert_close(g_fast, g_slow)


@pytest.mark.parametrize(("fast", "loop"), [(supcr_loss, supcr_loop), (supcon_loss, supcon_loop)])
def test_batch_size_normalisation(fast, loop):
    p, f = embeddings(5, seed=5)
    y = torch.tensor([0.0, 1.0, 1.0, 0.0, 1.0], dtype=torch.float64)
    mean = fast(p, f, y, TAU)
    by_batch = fast(p, f, y, TAU, batch_size=12)
    torch.testing.assert_close(by_batch, loop(p, f, y, TAU, batch_size=12))
    torch.testing.assert_close(by_batch, mean * 5 / 12)


@pytest.mark.parametrize(("fast", "loop"), [(supcr_loss, supcr_loop), (supcon_loss, supcon_loop)])
def test_single_sample(fast, loop):
    # R = 1: the only pair is (0, 0) and exp(s)/exp(s) = 1, so the loss is exactly zero.
    p, f = embeddings(1, seed=6)
    y = torch.tensor([0.3], dtype=torch.float64)
    loss = fast(p, f, y, TAU, batch_size=4)
    torch.testing.assert_close(loss, loop(p, f, y, TAU, batch_size=4))
    assert loss.item() == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("fast", [supcr_loss, supcon_loss])
def test_empty_task_gives_zero_with_grad(fast):
    p = torch.zeros(0, 8, requires_grad=True)
    f = torch.zeros(0, 8, requires_grad=True)
    loss = fast(p, f, torch.zeros(0), TAU, batch_size=4)
    assert loss.item() == 0.0
    assert loss.grad_fn is not None
    loss.backward()
    assert p.grad is not None and p.grad.shape == (0, 8)


@pytest.mark.parametrize(("fast", "loop"), [(supcr_loss, supcr_loop), (supcon_loss, supcon_loop)])
def test_all_equal_labels(fast, loop):
    # Every k is in every denominator and every j is a positive: both reduce to the same
    # InfoNCE-with-all-positives value.
    p, f = embeddings(6, seed=7)
    y = torch.full((6,), 0.5, dtype=torch.float64)
    torch.testing.assert_close(fast(p, f, y, TAU), loop(p, f, y, TAU))
    torch.testing.assert_close(supcr_loss(p, f, y, TAU), supcon_loss(p, f, y, TAU))


@pytest.mark.parametrize("n", [48, 256])
def test_supcr_matches_rank_n_contrast_reference(n):
    torch.manual_seed(n)
    p = F.normalize(torch.randn(n, 128), dim=1).requires_grad_()
    f = F.normalize(torch.randn(n, 128), dim=1).requires_grad_()
    y = torch.round((torch.rand(n) * 2 - 1) * 20) / 20  # many ties, as quantised steering has
    fast = supcr_loss(p, f, y, TAU, batch_size=n + 7)
    ref = supcr_loss_reference(p, f, y, TAU, batch_size=n + 7)
    torch.testing.assert_close(fast, ref, rtol=1e-5, atol=1e-5)
    for g_fast, g_ref in zip(grads(fast, p, f), grads(ref, p, f), strict=True):
        torch.testing.assert_close(g_fast, g_ref, rtol=1e-5, atol=1e-5)


def test_supcon_ignores_sample_order():
    p, f = embeddings(9, seed=8)
    y = torch.tensor([0, 1, 1, 0, 1, 0, 0, 1, 1], dtype=torch.float64)
    perm = torch.randperm(9, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(
        supcon_loss(p, f, y, TAU), supcon_loss(p[perm], f[perm], y[perm], TAU)
    )
    # Permuting only the future side breaks the pairing, so the value must change.
    assert not torch.isclose(supcon_loss(p, f, y, TAU), supcon_loss(p, f[perm], y, TAU))


def test_supcr_prefers_label_ordered_aligned_embeddings():
    # Embeddings on a half circle ordered by label, future = prospective: the ideal geometry.
    y = torch.linspace(-1, 1, 12, dtype=torch.float64)
    angle = (y + 1) * math.pi / 2
    z = torch.stack([angle.cos(), angle.sin()], dim=1)
    aligned = supcr_loss(z, z, y, TAU)
    perm = torch.randperm(12, generator=torch.Generator().manual_seed(1))
    shuffled = supcr_loss(z, z[perm], y, TAU)
    label_shuffled = supcr_loss(z[perm], z[perm], y, TAU)
    assert aligned < shuffled
    assert aligned < label_shuffled


def test_bfloat16_inputs_give_float32_loss_close_to_float64():
    p, f = embeddings(16, d=32, seed=9)
    y = steer_labels(16, seed=9)
    exact = supcr_loss(p, f, y, TAU)
    low = supcr_loss(p.detach().bfloat16(), f.detach().bfloat16(), y.float(), TAU)
    assert low.dtype == torch.float32
    assert torch.isfinite(low)
    assert low.item() == pytest.approx(exact.item(), rel=2e-2)


def mixed_batch(seed: int = 10, n: int = 12):
    g = torch.Generator().manual_seed(seed)
    projections = {
        "steer": F.normalize(torch.randn(n, 8, generator=g, dtype=torch.float64), dim=1),
        "coll": F.normalize(torch.randn(n, 8, generator=g, dtype=torch.float64), dim=1),
    }
    future = F.normalize(torch.randn(n, 8, generator=g, dtype=torch.float64), dim=1)
    task = torch.tensor([0, 1] * (n // 2))
    labels = torch.where(task == 0, torch.rand(n, generator=g, dtype=torch.float64) * 2 - 1, 1.0)
    labels[1::4] = 0.0
    return projections, future, labels, task


def test_prospective_loss_is_supcr_plus_beta_supcon_over_each_tasks_samples():
    projections, future, labels, task = mixed_batch()
    loss = ProspectiveContrastiveLoss(TAU, BetaSchedule(decay=1.0, epoch0=1))
    out = loss(projections, future, labels, task, epoch=2)
    s, c = task == 0, task == 1
    supcr = supcr_loop(projections["steer"][s], future[s], labels[s], TAU, batch_size=12)
    supcon = supcon_loop(projections["coll"][c], future[c], labels[c], TAU, batch_size=12)
    torch.testing.assert_close(out["supcr"], supcr)
    torch.testing.assert_close(out["supcon"], supcon)
    torch.testing.assert_close(out["loss"], supcr + (1 - math.exp(-1)) * supcon)
    assert out["beta"].item() == pytest.approx(1 - math.exp(-1))  # the β applied
    given = loss(projections, future, labels, task, epoch=2, beta=1.0)
    torch.testing.assert_close(given["loss"], supcr + supcon)
    assert given["beta"].item() == 1.0
    # Without normalise_by_batch each term is a plain mean over its own anchors.
    plain = ProspectiveContrastiveLoss(TAU, BetaSchedule(1.0, 1), normalise_by_batch=False)
    out = plain(projections, future, labels, task, epoch=2)
    torch.testing.assert_close(out["supcr"], supcr * 2)


def test_prospective_loss_with_one_projector_trains_it_at_weight_one():
    projections, future, labels, task = mixed_batch()
    loss = ProspectiveContrastiveLoss(TAU, BetaSchedule(decay=1.0, epoch0=5))
    out = loss({"coll": projections["coll"]}, future, labels, task, epoch=0)  # β(0) = 0
    assert set(out) == {"loss", "supcon", "beta"}
    torch.testing.assert_close(out["loss"], out["supcon"])
    assert out["beta"].item() == 1.0  # not the schedule's β(0) = 0
    assert out["loss"] > 0


def test_supcon_matches_loop_reference():
    p, f = embeddings(20, seed=11)
    y = torch.tensor([0, 1] * 10, dtype=torch.float64)
    torch.testing.assert_close(
        supcon_loss(p, f, y, TAU, batch_size=30), supcon_loss_reference(p, f, y, TAU, 30)
    )


def test_bad_arguments_raise():
    p, f = embeddings(3)
    y = torch.zeros(3)
    with pytest.raises(MulvprlError, match="temperature"):
        supcr_loss(p, f, y, 0.0)
    with pytest.raises(MulvprlError, match="batch_size"):
        supcon_loss(p, f, y, TAU, batch_size=0)
    with pytest.raises(ValueError, match="labels"):
        supcr_loss(p, f, torch.zeros(4), TAU)
    with pytest.raises(ValueError, match="embeddings"):
        supcon_loss(p, f[:2], y, TAU)
