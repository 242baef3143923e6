"""Streaming inference equals re-encoding the whole window, for every wiring of the systems."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tiny_systems import (
    SIZE,
    Doubled,
    conv3d_lstm_net,
    deepexplorer_net,
    dronet_net,
    dronet_stage,
    mulvprl_stage,
)

from mulvprl.control import CombinedPolicy, StreamingPolicy, policy_from_trained
from mulvprl.errors import MulvprlError


def frames(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (n, *SIZE), dtype=np.uint8)


def reference_windows(
    module: torch.nn.Module, video: np.ndarray, history: int, step: int, warmup: str
) -> list[dict[str, torch.Tensor]]:
    """Re-encode [t−kn, …, t] from scratch for every t, with the warm-up frames before 0."""
    x = torch.from_numpy(video).float() / 255.0
    pad = torch.zeros_like(x[:1]) if warmup == "zeros" else x[:1]
    span = history * step
    padded = torch.cat([pad.expand(span, *x.shape[1:]), x])
    out = []
    with torch.inference_mode():
        for t in range(len(x)):
            window = padded[t : t + span + 1 : step][None, :, None]
            out.append(module(window))
    return out


@pytest.mark.parametrize("warmup", ["zeros", "repeat"])
@pytest.mark.parametrize(
    ("build", "history", "step", "streams"),
    [
        (mulvprl_stage, 3, 2, True),
        (dronet_net, 0, 1, True),
        (dronet_stage, 2, 1, True),
        (deepexplorer_net, 9, 1, True),
        (conv3d_lstm_net, 3, 1, False),
        (Doubled, 3, 2, False),
    ],
)
def test_streaming_equals_reencoding(build, history: int, step: int, streams: bool, warmup: str):
    module = build()
    policy = StreamingPolicy(module, SIZE, history=history, step=step, warmup=warmup)
    assert policy.streaming is streams
    video = frames(history * step + 5)
    expected = reference_windows(module, video, history, step, warmup)
    for frame, ref in zip(video, expected, strict=True):
        pred = policy(frame)
        assert pred.steer == pytest.approx(float(ref["steer"][0]), abs=1e-5)
        if "coll" in ref:
            assert pred.coll_prob == pytest.approx(float(torch.sigmoid(ref["coll"][0])), abs=1e-5)
        else:
            assert pred.coll_prob is None


def test_reset_forgets_the_past() -> None:
    policy = StreamingPolicy(mulvprl_stage(), SIZE)
    video = frames(8)
    first = [policy(f) for f in video]
    policy.reset()
    again = [policy(f) for f in video]
    assert first == again
    assert first[0] != first[-1]


def test_frames_of_another_size_are_preprocessed_or_refused() -> None:
    data = {"width": SIZE[1], "height": SIZE[0], "crop": None, "history": 3, "step": 2}
    policy = policy_from_trained(mulvprl_stage(), data)
    big = np.random.default_rng(0).integers(0, 256, (SIZE[0] * 2, SIZE[1] * 2, 3), np.uint8)
    assert np.isfinite(policy(big).steer)
    raw = StreamingPolicy(mulvprl_stage(), SIZE)
    with pytest.raises(MulvprlError, match="expected"):
        raw(big[..., 0])


def test_steering_only_system_takes_collision_from_a_second_policy() -> None:
    steer_only = StreamingPolicy(mulvprl_stage(tasks=("steer",)), SIZE)
    assert not steer_only.has_coll
    alone_steer = StreamingPolicy(mulvprl_stage(tasks=("steer",)), SIZE)
    alone_coll = StreamingPolicy(mulvprl_stage(), SIZE)
    combined = CombinedPolicy(steer_only, StreamingPolicy(mulvprl_stage(), SIZE))
    for frame in frames(4):
        got = combined(frame)
        assert got.steer == pytest.approx(alone_steer(frame).steer)
        assert got.coll_prob == pytest.approx(alone_coll(frame).coll_prob)
    with pytest.raises(MulvprlError, match="collision head"):
        CombinedPolicy(alone_coll, alone_steer)(frames(1)[0])


def test_a_collision_only_system_serves_as_the_collision_policy() -> None:
    coll_only = StreamingPolicy(mulvprl_stage(tasks=("coll",)), SIZE)
    assert coll_only.has_coll and not coll_only.has_steer
    steer = StreamingPolicy(mulvprl_stage(tasks=("steer",)), SIZE)
    alone_steer = StreamingPolicy(mulvprl_stage(tasks=("steer",)), SIZE)
    alone_coll = StreamingPolicy(mulvprl_stage(tasks=("coll",)), SIZE)
    combined = CombinedPolicy(steer, coll_only)
    for frame in frames(4):
        got = combined(frame)
        assert got.steer == pytest.approx(alone_steer(frame).steer)
        assert got.coll_prob == pytest.approx(alone_coll(frame).coll_prob)
