"""The paper's metrics over mixed batches: names, values against direct formulas, the p >= 0.5
collision rule, the references, and tasks left out."""

from __future__ import annotations

import pytest
import torch

from mulvprl.metrics import NavigationMetrics, collision_decisions
from mulvprl.tasks import COLL, STEER

KEYS = {
    "steer_mse",
    "steer_rmse",
    "steer_eva",
    "steer_acc_0.05",
    "steer_acc_0.1",
    "steer_acc_0.2",
    "steer_rmse_constant",
    "coll_bce",
    "coll_acc",
    "coll_precision",
    "coll_recall",
    "coll_f1",
    "coll_acc_majority",
    "loss",
}


def mixed(seed: int = 0, n: int = 40) -> tuple[dict, dict]:
    g = torch.Generator().manual_seed(seed)
    task = torch.tensor([STEER, COLL] * (n // 2))
    steer_label = torch.rand(n, generator=g) - 0.5
    coll_label = (torch.rand(n, generator=g) > 0.4).float()
    label = torch.where(task == STEER, steer_label, coll_label)
    outputs = {
        "steer": label + 0.1 * torch.randn(n, generator=g),
        "coll": torch.randn(n, generator=g),
    }
    return outputs, {"label": label, "task": task}


def test_values_match_the_formulas_over_each_tasks_samples() -> None:
    metrics = NavigationMetrics(("steer", "coll"))
    metrics.set_references(steer_mean=0.05, coll_majority=1)
    outputs, batch = mixed()
    for half in (slice(0, 20), slice(20, 40)):  # two batches accumulate
        metrics.update(
            {k: v[half] for k, v in outputs.items()}, {k: v[half] for k, v in batch.items()}
        )
    values = {k: float(v) for k, v in metrics.compute().items()}
    assert set(values) == KEYS

    s, c = batch["task"] == STEER, batch["task"] == COLL
    y, y_hat = batch["label"][s], outputs["steer"][s]
    err = y_hat - y
    assert values["steer_mse"] == pytest.approx(float(err.square().mean()), rel=1e-6)
    assert values["steer_rmse"] == pytest.approx(float(err.square().mean().sqrt()), rel=1e-6)
    assert values["steer_eva"] == pytest.approx(
        float(1 - err.var(correction=0) / y.var(correction=0)), rel=1e-5
    )
    for e in (0.05, 0.1, 0.2):
        assert values[f"steer_acc_{e:g}"] == pytest.approx(float((err.abs() < e).float().mean()))
    assert values["steer_rmse_constant"] == pytest.approx(
        float((y - 0.05).square().mean().sqrt()), rel=1e-6
    )

    t, p = batch["label"][c], torch.sigmoid(outputs["coll"][c])
    pred = (p >= 0.5).float()
    tp, fp, fn = (
        float((pred * t).sum()),
        float((pred * (1 - t)).sum()),
        float(((1 - pred) * t).sum()),
    )
    assert values["coll_acc"] == pytest.approx(float((pred == t).float().mean()))
    assert values["coll_precision"] == pytest.approx(tp / (tp + fp))
    assert values["coll_recall"] == pytest.approx(tp / (tp + fn))
    assert values["coll_f1"] == pytest.approx(2 * tp / (2 * tp + fp + fn))
    bce = -(t * p.log() + (1 - t) * (1 - p).log()).mean()
    assert values["coll_bce"] == pytest.approx(float(bce), rel=1e-5)
    assert values["coll_acc_majority"] == pytest.approx(float(t.mean()))
    assert values["loss"] == pytest.approx(values["steer_mse"] + values["coll_bce"])


def test_probability_one_half_counts_as_a_collision() -> None:
    # sigmoid(0) == 0.5 exactly: the paper and DroNet call it positive (torchmetrics' own
    # threshold would not).
    assert torch.sigmoid(torch.tensor(0.0)).item() == 0.5
    assert collision_decisions(torch.tensor([0.4999, 0.5, 0.5001])).tolist() == [0, 1, 1]
    metrics = NavigationMetrics(("coll",))
    metrics.update(
        {"coll": torch.tensor([0.0, 0.0, -3.0])},
        {"label": torch.tensor([1.0, 1.0, 0.0]), "task": torch.full((3,), COLL)},
    )
    values = metrics.compute()
    assert values["coll_recall"].item() == 1.0
    assert values["coll_acc"].item() == 1.0
    assert values["coll_precision"].item() == 1.0


def test_tasks_without_samples_or_head_and_references_are_left_out() -> None:
    outputs, batch = mixed()
    steer_only = {k: v[batch["task"] == STEER] for k, v in batch.items()}
    metrics = NavigationMetrics(("steer", "coll"))
    metrics.update({k: v[batch["task"] == STEER] for k, v in outputs.items()}, steer_only)
    assert {k for k in metrics.compute() if k.startswith("coll")} == set()

    no_refs = NavigationMetrics(("coll",), references=False)
    no_refs.update(outputs, batch)
    assert set(no_refs.compute()) == {k for k in KEYS if k.startswith("coll")} - {
        "coll_acc_majority"
    } | {"loss"}
    no_refs.reset()
    assert set(no_refs.compute()) == {"loss"}
