"""Baseline losses (ACO+CL, ViViT+CL, DeepExplorer+SIL) against direct loops."""

import pytest
import torch
import torch.nn.functional as F

from mulvprl.losses import aco_loss, deepexplorer_loss, positiveness_weighted_loss

TAU = 0.2


def unit(n, d=6, seed=0):
    g = torch.Generator().manual_seed(seed)
    return F.normalize(torch.randn(n, d, generator=g, dtype=torch.float64), dim=1).requires_grad_()


def soft_contrast_loop(a, c, weight, tau, batch_size=None):
    """−(1/B) Σ_i Σ_j w(i, j) log(exp(s_ij) / Σ_k exp(s_ik)) / Σ_j w(i, j), looped."""
    n = a.shape[0]
    total = a.new_zeros(())
    for i in range(n):
        den = sum(torch.exp(a[i] @ c[k] / tau) for k in range(n))
        num = sum(weight(i, j) * torch.log(torch.exp(a[i] @ c[j] / tau) / den) for j in range(n))
        total = total - num / sum(weight(i, j) for j in range(n))
    return total / (batch_size or n)


@pytest.mark.parametrize("seed", [0, 1])
def test_aco_matches_loop(seed):
    iq, ik, aq, ak = (unit(6, seed=seed * 10 + s) for s in range(4))
    steer = torch.tensor([0.0, 0.03, 0.5, 0.52, 0.549, -0.3], dtype=torch.float64)
    out = aco_loss(iq, ik, aq, ak, steer, TAU, epsilon=0.05, action_weight=0.5)
    inst = soft_contrast_loop(iq, ik, lambda i, j: float(i == j), TAU)
    act = soft_contrast_loop(
        aq, ak, lambda i, j: float(abs(float(steer[i] - steer[j])) < 0.05), TAU
    )
    torch.testing.assert_close(out["instance"], inst)
    torch.testing.assert_close(out["action"], act)
    torch.testing.assert_close(out["loss"], inst + 0.5 * act)
    grads = torch.autograd.grad(out["loss"], (iq, ik, aq, ak))
    loop_grads = torch.autograd.grad(inst + 0.5 * act, (iq, ik, aq, ak))
    for a, b in zip(grads, loop_grads, strict=True):
        torch.testing.assert_close(a, b)


def test_aco_epsilon_decides_the_positives():
    iq, ik, aq, ak = (unit(4, seed=s) for s in range(4))
    steer = torch.tensor([0.0, 0.045, 0.2, 0.9], dtype=torch.float64)
    strict = aco_loss(iq, ik, aq, ak, steer, TAU, epsilon=0.04)["action"]
    loose = aco_loss(iq, ik, aq, ak, steer, TAU, epsilon=0.05)["action"]
    only_self = soft_contrast_loop(aq, ak, lambda i, j: float(i == j), TAU)
    torch.testing.assert_close(strict, only_self)
    assert not torch.isclose(strict, loose)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_positiveness_weighted_matches_loop(seed):
    a, c = unit(7, seed=seed), unit(7, seed=seed + 50)
    g = torch.Generator().manual_seed(seed)
    labels = torch.rand(7, 3, generator=g, dtype=torch.float64) * 2 - 1
    labels[2] = 0.0  # straight flight: a zero label vector

    def weight(i, j):
        if i == j:
            return 1.0
        vi, vj = labels[i], labels[j]
        if vi.norm() == 0 or vj.norm() == 0:
            return 0.0
        return max(0.0, float(vi @ vj / (vi.norm() * vj.norm())))

    loss = positiveness_weighted_loss(a, c, labels, TAU, batch_size=10)
    loop = soft_contrast_loop(a, c, weight, TAU, batch_size=10)
    torch.testing.assert_close(loss, loop)
    for x, y in zip(
        torch.autograd.grad(loss, (a, c)), torch.autograd.grad(loop, (a, c)), strict=True
    ):
        torch.testing.assert_close(x, y)


def test_positiveness_ignores_opposite_turns():
    # Opposite turns have negative cosine, clipped to 0: same loss as instance-only contrast.
    a, c = unit(2, seed=3), unit(2, seed=4)
    labels = torch.tensor([[0.2, 0.4], [-0.1, -0.3]], dtype=torch.float64)
    loss = positiveness_weighted_loss(a, c, labels, TAU)
    torch.testing.assert_close(loss, soft_contrast_loop(a, c, lambda i, j: float(i == j), TAU))


def _deepexplorer_inputs(steering: int = 2, sequences: int = 3, pairs: int = 2, dim: int = 2):
    g = torch.Generator().manual_seed(0)

    def draw(*shape):
        return torch.randn(*shape, generator=g, dtype=torch.float64).requires_grad_()

    return {
        "steer_pred": draw(steering),
        "steer_label": torch.rand(steering, generator=g, dtype=torch.float64),
        "step_steer_pred": draw(steering, pairs),
        "step_steer_label": torch.rand(steering, pairs, generator=g, dtype=torch.float64),
        "step_predicted": draw(sequences, pairs, dim),
        "step_observed": draw(sequences, pairs, dim),
        "predicted_feature": draw(sequences, dim),
        "actual_feature": draw(sequences, dim),
    }


def test_deepexplorer_loss_by_hand():
    """Two steering sequences of 3 observed frames (2 pairs); 1-d features."""
    out = deepexplorer_loss(
        steer_pred=torch.tensor([0.5, -0.5]),
        steer_label=torch.tensor([0.0, 0.0]),
        step_steer_pred=torch.tensor([[1.0, 0.0], [0.0, 0.0]]),
        step_steer_label=torch.tensor([[0.0, 0.0], [0.0, 2.0]]),
        step_predicted=torch.tensor([[[1.0], [2.0]], [[0.0], [0.0]]]),
        step_observed=torch.tensor([[[0.0], [0.0]], [[0.0], [3.0]]]),
        predicted_feature=torch.tensor([[1.0], [1.0]]),
        actual_feature=torch.tensor([[0.0], [2.0]]),
    )
    assert out["mse"].item() == pytest.approx((0.25 + 0.25) / 2)
    assert out["step_mse"].item() == pytest.approx((1 + 0 + 0 + 4) / 4)
    assert out["step_feature"].item() == pytest.approx((1 + 4 + 0 + 9) / 4)
    assert out["feature"].item() == pytest.approx((1 + 1) / 2)
    assert out["loss"].item() == pytest.approx(0.25 + 1.25 + 3.5 + 1.0)


def test_deepexplorer_loss_matches_loops_and_detaches_no_target():
    x = _deepexplorer_inputs(steering=2, sequences=3, pairs=2, dim=4)
    out = deepexplorer_loss(**x)
    mse = sum((x["steer_pred"][i] - x["steer_label"][i]) ** 2 for i in range(2)) / 2
    step_mse = sum(
        (x["step_steer_pred"][i, p] - x["step_steer_label"][i, p]) ** 2
        for i in range(2)
        for p in range(2)
    ) / (2 * 2)
    # The source's my_feat_pred_loss: mean over the feature, then over rows (B·(T−1) of them).
    step_rows = [
        ((x["step_predicted"][i, p] - x["step_observed"][i, p]) ** 2).mean()
        for i in range(3)
        for p in range(2)
    ]
    rows = [((x["predicted_feature"][i] - x["actual_feature"][i]) ** 2).mean() for i in range(3)]
    expected = {
        "mse": mse,
        "step_mse": step_mse,
        "step_feature": sum(step_rows) / len(step_rows),
        "feature": sum(rows) / len(rows),
    }
    for key, value in expected.items():
        torch.testing.assert_close(out[key], value)
    torch.testing.assert_close(out["loss"], sum(expected.values()))
    out["loss"].backward()
    for key in ("step_observed", "actual_feature", "step_predicted", "predicted_feature"):
        assert x[key].grad is not None and x[key].grad.abs().sum() > 0, key


def test_deepexplorer_without_steering_samples_keeps_the_feature_terms():
    x = _deepexplorer_inputs(steering=0)
    out = deepexplorer_loss(**x)
    assert out["mse"].item() == 0.0 and out["step_mse"].item() == 0.0
    torch.testing.assert_close(out["loss"], out["feature"] + out["step_feature"])
    out["loss"].backward()
    assert x["predicted_feature"].grad.abs().sum() > 0
