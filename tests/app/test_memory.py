"""mulvprl-train and host memory: checkpointing only above the budget, a one-line error before
training where a step cannot fit."""

from __future__ import annotations

from pathlib import Path

import pytest

from mulvprl import memory, training


def test_quickstart_sizes_train_without_checkpointing(
    compose_train, tmp_path: Path, monkeypatch
) -> None:
    decisions = []
    plan = memory.plan_checkpointing

    def spy(*args, **kwargs) -> bool:
        decisions.append(plan(*args, **kwargs))
        return decisions[-1]

    monkeypatch.setattr(memory, "plan_checkpointing", spy)
    training.train_stages(compose_train("debug=smoke"), tmp_path / "run")
    assert decisions == [False, False]  # stage I and stage II


def test_checkpointed_training_runs_end_to_end(compose_train, tmp_path: Path) -> None:
    cfg = compose_train(
        "debug=smoke",
        "experiment=deepexplorer_mulvprl",
        "memory.checkpointing=always",
        "trainer.limit_test_batches=null",  # the first batches hold collision frames only
    )
    metrics = training.train_stages(cfg, tmp_path / "run")
    assert metrics["test/steer_rmse"] >= 0


def test_a_run_that_cannot_fit_stops_before_training(compose_train, tmp_path: Path) -> None:
    cfg = compose_train("debug=smoke", "memory.budget_gb=0.01")
    with pytest.raises(memory.MemoryBudgetError) as info:
        training.train_stages(cfg, tmp_path / "run")
    message = str(info.value)
    assert message.startswith("experiment=mulvprl data=sim stage contrastive: estimated peak")
    assert "memory.budget_gb=0.01" in message and "data.batch_size" in message
    assert not list((tmp_path / "run").rglob("*.ckpt"))
