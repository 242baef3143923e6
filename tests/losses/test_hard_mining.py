"""DroNet's hard mining against a direct port of its code (rpg_public_dronet: utils.py
`hard_mining_mse` / `hard_mining_entropy`, log_utils.py `MyCallback`)."""

import math

import numpy as np
import pytest
import torch

from mulvprl.losses import HardMining, MulSLLoss, mulsl_loss
from mulvprl.tasks import COLL, STEER


def dronet_hard_mining(per_sample: np.ndarray, is_task: np.ndarray, k: int) -> float:
    """Its loss functions: t·l over the batch, the top min(k, n) of them summed, divided by k."""
    losses = is_task * per_sample
    k_min = min(k, int(is_task.sum()))
    return float(np.sort(losses)[::-1][:k_min].sum() / k)


def dronet_k_set_at_end_of(epoch: int, batch_size: int, floor: int) -> int:
    """`MyCallback.on_epoch_end`: k for the next epoch."""
    shrink = np.maximum(0.0, 1.0 - np.exp(-1.0 / 30.0 * (epoch - 30.0)))
    return int(np.round(batch_size - (batch_size - floor) * shrink))


def dronet_k_used_in(epoch: int, batch_size: int, floor: int) -> int:
    """k starts as the batch size (`tf.Variable(FLAGS.batch_size)`) and changes at epoch ends."""
    return batch_size if epoch == 0 else dronet_k_set_at_end_of(epoch - 1, batch_size, floor)


def batch(n_steer: int, n_coll: int, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    b = n_steer + n_coll
    task = torch.tensor([STEER] * n_steer + [COLL] * n_coll)[torch.randperm(b, generator=g)]
    labels = torch.where(
        task == STEER, torch.rand(b, generator=g) * 2 - 1, (torch.rand(b, generator=g) > 0.5) * 1.0
    ).double()
    steer = torch.randn(b, generator=g, dtype=torch.float64)
    coll = torch.randn(b, generator=g, dtype=torch.float64)
    return steer, coll, labels, task


def ported_terms(steer, coll, labels, task, k_steer, k_coll):
    is_steer = (task == STEER).double().numpy()
    prob = torch.sigmoid(coll).numpy()
    y = labels.numpy()
    bce = -(y * np.log(prob) + (1 - y) * np.log(1 - prob))
    mse = (steer.numpy() - y) ** 2
    return (
        dronet_hard_mining(mse, is_steer, k_steer),
        dronet_hard_mining(bce, 1 - is_steer, k_coll),
    )


@pytest.mark.parametrize(
    ("n_steer", "n_coll", "k_steer", "k_coll"),
    [
        (24, 8, 32, 32),  # k > n: B = 32 with 8 collision samples, the first 30 epochs
        (24, 8, 10, 5),  # k < n for both terms
        (5, 27, 10, 5),  # k > n for steering, k < n for collision
    ],
)
def test_hard_mining_matches_dronets_formula(n_steer, n_coll, k_steer, k_coll) -> None:
    steer, coll, labels, task = batch(n_steer, n_coll)
    out = mulsl_loss(steer, coll, labels, task, 1.0, k_steer=k_steer, k_coll=k_coll)
    mse, bce = ported_terms(steer, coll, labels, task, k_steer, k_coll)
    assert out["mse"].item() == pytest.approx(mse, rel=1e-12)
    assert out["bce"].item() == pytest.approx(bce, rel=1e-12)


def test_with_k_above_the_task_count_the_sum_is_divided_by_k() -> None:
    steer, coll, labels, task = batch(24, 8)
    out = mulsl_loss(steer, coll, labels, task, 1.0, k_steer=32, k_coll=32)
    plain = mulsl_loss(steer, coll, labels, task, 1.0)
    # 8 collision samples of a batch of 32: a quarter of their mean, as DroNet weighs them.
    assert out["bce"].item() == pytest.approx(plain["bce"].item() * 8 / 32)
    assert out["mse"].item() == pytest.approx(plain["mse"].item() * 24 / 32)


@pytest.mark.parametrize("batch_size", [32, 48])
def test_epoch_e_uses_the_k_dronet_set_at_the_end_of_epoch_e_minus_1(batch_size) -> None:
    mining = HardMining(mse_floor=10, bce_floor=5)
    for epoch in range(120):
        expected = (
            dronet_k_used_in(epoch, batch_size, 10),
            dronet_k_used_in(epoch, batch_size, 5),
        )
        assert mining.k(epoch, batch_size) == expected, epoch
    assert mining.k(0, 32) == mining.k(1, 32) == (32, 32)
    assert mining.k(31, 32) == (32, 32)  # k(30): the shrinking starts after epoch 30
    k_31 = round(32 - 22 * (1 - math.exp(-1 / 30)))  # set at the end of epoch 31
    assert mining.k(32, 32)[0] == k_31 == 31


def test_the_loss_module_mines_with_the_previous_epochs_k() -> None:
    steer, coll, labels, task = batch(20, 12)
    loss = MulSLLoss(beta=None, hard_mining=HardMining())
    for epoch in (0, 31, 60):
        out = loss(steer, coll, labels, task, epoch)
        k = (dronet_k_used_in(epoch, 32, 10), dronet_k_used_in(epoch, 32, 5))
        mse, bce = ported_terms(steer, coll, labels, task, *k)
        assert out["mse"].item() == pytest.approx(mse, rel=1e-12)
        assert out["bce"].item() == pytest.approx(bce, rel=1e-12)
