"""The protocol's time model from the throughput screen, against a hand computation."""

from __future__ import annotations

import pytest

from mulvprl.compare.budget import job_seconds, protocol_seconds

ROW = {"system": "a", "stages": ["train"], "train_step_s": 1.0, "eval_batch_s": 0.5,
       "train_batches": 10, "val_batches": 2, "test_batches": 3}  # fmt: skip
TWO_STAGES = ROW | {"system": "b", "stages": ["contrastive", "head"]}


def test_job_seconds_counts_steps_validation_test_and_the_feature_pass() -> None:
    # 25 steps = 3 epochs: 3 validation passes of 2 batches, test and prediction passes of 3
    assert job_seconds(ROW, 25, overhead_s=4.0) == pytest.approx(4 + 25 + 0.5 * (6 + 6))
    # stage II first caches the frozen features of the training and validation sets
    assert job_seconds(TWO_STAGES, 25, 4.0) == pytest.approx(35 + 0.5 * 12)


def test_protocol_seconds_adds_every_seed_and_the_mirrored_runs() -> None:
    total = protocol_seconds([ROW, TWO_STAGES], 25, 3, ["a", "missing"], 2, 4.0)
    assert total == pytest.approx(3 * (35 + 41) + 2 * 35)
