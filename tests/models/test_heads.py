import pytest
import torch

from mulvprl.errors import MulvprlError
from mulvprl.models import (
    DroNetEncoder,
    FrameSequenceEncoder,
    LastFrame,
    TaskHeads,
)


def test_heads_on_per_task_projections():
    heads = TaskHeads(128)
    out = heads({"steer": torch.randn(5, 128), "coll": torch.randn(5, 128)})
    assert set(out) == {"steer", "coll"}
    assert all(v.shape == (5,) for v in out.values())


def test_heads_use_their_own_task_input():
    heads = TaskHeads(4, tasks=("steer", "coll"))
    a, b = torch.randn(2, 4), torch.randn(2, 4)
    out = heads({"steer": a, "coll": b})
    torch.testing.assert_close(out["coll"], heads.heads["coll"](b).squeeze(-1))
    torch.testing.assert_close(out["steer"], heads.heads["steer"](a).squeeze(-1))


def test_heads_on_a_shared_feature_and_missing_task():
    heads = TaskHeads(8, tasks=("steer",))
    assert heads(torch.randn(3, 8))["steer"].shape == (3,)
    with pytest.raises(MulvprlError, match="steer"):
        heads({"coll": torch.randn(3, 8)})


def test_heads_keras_init_zero_bias():
    heads = TaskHeads()
    assert all(torch.count_nonzero(h.bias) == 0 for h in heads.heads.values())


def test_heads_on_a_dronet_sequence_encoder_output_both_tasks():
    enc = DroNetEncoder((40, 40))
    sequence, heads = FrameSequenceEncoder(enc, LastFrame(enc.out_dim)), TaskHeads(enc.out_dim)
    out = heads(sequence(torch.rand(2, 1, 1, 40, 40)))
    assert heads.tasks == ("steer", "coll")
    assert all(v.shape == (2,) for v in out.values())
    assert len(sequence.l2_kernels()) == 6
