"""Keras inverse-time decay: lr / (1 + decay·step), stepped per optimisation step."""

import pytest
import torch

from mulvprl.errors import MulvprlError
from mulvprl.optim import keras_inverse_time_decay


def test_lr_factor_after_n_steps():
    w = torch.nn.Parameter(torch.zeros(2))
    opt = torch.optim.Adam([w], lr=1e-3)
    sched = keras_inverse_time_decay(opt, decay=1e-2)
    seen = []
    for _ in range(5):
        seen.append(opt.param_groups[0]["lr"])
        w.sum().backward()
        opt.step()
        sched.step()
    expected = [1e-3 / (1 + 1e-2 * step) for step in range(5)]
    assert seen == pytest.approx(expected, rel=1e-12)
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-3 / 1.05)


def test_state_dict_round_trip_resumes_the_decay():
    w = torch.nn.Parameter(torch.zeros(1))
    opt = torch.optim.SGD([w], lr=1.0)
    sched = keras_inverse_time_decay(opt, decay=0.5)
    for _ in range(3):
        opt.step()
        sched.step()
    state = sched.state_dict()
    opt2 = torch.optim.SGD([torch.nn.Parameter(torch.zeros(1))], lr=1.0)
    sched2 = keras_inverse_time_decay(opt2, decay=0.5)
    sched2.load_state_dict(state)
    opt2.step()
    sched2.step()
    assert opt2.param_groups[0]["lr"] == pytest.approx(1 / (1 + 0.5 * 4))


def test_negative_decay_is_rejected():
    opt = torch.optim.SGD([torch.nn.Parameter(torch.zeros(1))], lr=1.0)
    with pytest.raises(MulvprlError, match="decay"):
        keras_inverse_time_decay(opt, decay=-1e-4)


def test_a_stage_takes_one_learning_rate_schedule():
    from functools import partial

    from mulvprl.lightning_modules.base import StageModule

    step_lr = partial(torch.optim.lr_scheduler.StepLR, step_size=40)
    with pytest.raises(MulvprlError, match=r"lr_decay=1e-05 and a scheduler"):
        StageModule(torch.optim.Adam, lr_decay=1e-5, scheduler=step_lr)
