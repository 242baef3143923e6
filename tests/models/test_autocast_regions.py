"""Under bfloat16 autocast only the convolutional trunk runs in bfloat16: MulVPRL's embeddings,
projections and heads stay float32 and close to the float32 model's."""

from __future__ import annotations

import torch

from mulvprl.lightning_modules import SupervisedStage
from mulvprl.models import GRUTemporal, KerasLinear, MulVPRLEncoder, ProspectiveBackbone, TaskHeads

SIZE = (48, 64)


def backbone() -> ProspectiveBackbone:
    torch.manual_seed(0)
    return ProspectiveBackbone(
        MulVPRLEncoder(SIZE, embed_dim=16),
        GRUTemporal(16, 32),
        {"steer": KerasLinear(32, 8), "coll": KerasLinear(32, 8)},
    ).eval()


def test_embeddings_projections_and_heads_are_float32_under_autocast() -> None:
    net = backbone()
    stage = SupervisedStage(net, TaskHeads(8), optimizer=torch.optim.Adam).eval()
    frames, future = torch.rand(3, 4, 1, *SIZE), torch.rand(3, 1, *SIZE)
    with torch.no_grad():
        exact = stage(frames)
        exact_projections, exact_future = net.forward_with_future(frames, future)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            assert net.encoder.trunk(future).dtype == torch.bfloat16
            projections, future_embedding = net.forward_with_future(frames, future)
            out = stage(frames)
    assert future_embedding.dtype == torch.float32
    assert all(p.dtype == torch.float32 for p in projections.values())
    assert all(v.dtype == torch.float32 for v in out.values())
    torch.testing.assert_close(future_embedding, exact_future, atol=0.05, rtol=0)
    for task in exact:
        torch.testing.assert_close(projections[task], exact_projections[task], atol=0.05, rtol=0)
        torch.testing.assert_close(out[task], exact[task], atol=0.05, rtol=0)
