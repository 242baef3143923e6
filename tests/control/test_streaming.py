"""Streaming inference equals re-encoding the whole window, for every wiring of the systems, and
a batch of streams stepped together equals each stream stepped alone."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import torch
from tiny_systems import (
    SIZE,
    Doubled,
    Opaque,
    conv3d_lstm_net,
    deepexplorer_net,
    dronet_net,
    dronet_stage,
    mulvprl_stage,
    sequential_net,
)

from mulvprl.control import (
    CombinedPolicy,
    StreamingPolicy,
    TrainedModel,
    flying_policy,
    policy_from_trained,
)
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
        (sequential_net, 2, 2, True),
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


@pytest.mark.parametrize("warmup", ["zeros", "repeat"])
@pytest.mark.parametrize(
    ("build", "history", "step"),
    [
        (mulvprl_stage, 3, 2),
        (deepexplorer_net, 9, 1),
        (dronet_stage, 2, 1),
        (conv3d_lstm_net, 3, 1),
    ],
)
def test_a_batch_of_streams_equals_each_stream_alone(build, history: int, step: int, warmup: str):
    """S streams in one call per step: stream 1 is reset midway, stream 2 skips some steps."""
    module = build()
    s, n = 3, history * step + 6
    batch = StreamingPolicy(module, SIZE, history=history, step=step, warmup=warmup, streams=s)
    alone = [
        StreamingPolicy(module, SIZE, history=history, step=step, warmup=warmup) for _ in "abc"
    ]
    videos = [frames(n, seed=10 + i) for i in range(s)]
    for t in range(n):
        if t == 4:
            batch.reset([1])
            alone[1].reset()
        active = [i for i in range(s) if not (i == 2 and t % 3 == 1)]
        got = batch.step([videos[i][t] for i in active], active)
        for i, pred in zip(active, got, strict=True):
            ref = alone[i](videos[i][t])
            assert pred.steer == pytest.approx(ref.steer, abs=1e-5)
            if ref.coll_prob is None:
                assert pred.coll_prob is None
            else:
                assert pred.coll_prob == pytest.approx(ref.coll_prob, abs=1e-5)
    assert batch.frames_seen.tolist() == [n, n - 4, n - len(range(1, n, 3))]


def test_batched_steps_are_checked() -> None:
    batch = StreamingPolicy(mulvprl_stage(), SIZE, streams=2)
    two = list(frames(2))
    with pytest.raises(MulvprlError, match="one per stream"):
        batch.step(two[:1])
    with pytest.raises(MulvprlError, match="given twice"):
        batch.step(two, [1, 1])
    with pytest.raises(MulvprlError, match="indices in"):
        batch.step(two[:1], [2])
    with pytest.raises(MulvprlError, match="step"):
        batch(two[0])
    combined = CombinedPolicy(
        StreamingPolicy(mulvprl_stage(tasks=("steer",)), SIZE, streams=2),
        StreamingPolicy(mulvprl_stage(), SIZE, streams=2),
    )
    alone = StreamingPolicy(mulvprl_stage(), SIZE)
    first = combined.step(two[::-1])[1]
    assert first.coll_prob == pytest.approx(alone(two[0]).coll_prob, abs=1e-5)


def test_a_module_that_cannot_stream_says_so_and_is_logged(caplog) -> None:
    with caplog.at_level(logging.INFO, logger="mulvprl"):
        policy = StreamingPolicy(conv3d_lstm_net(), SIZE, history=3, step=1)
    assert not policy.streaming
    assert "SupervisedNet has no per-frame encoder" in caplog.text
    assert "defines no stream_parts" not in caplog.text


def test_an_unknown_module_falls_back_to_reencoding_with_a_logged_message(caplog) -> None:
    module = Opaque()
    with caplog.at_level(logging.INFO, logger="mulvprl"):
        policy = StreamingPolicy(module, SIZE, history=2, step=2)
    assert not policy.streaming
    assert "Opaque defines no stream_parts()" in caplog.text
    video = frames(7)
    expected = reference_windows(module, video, 2, 2, "zeros")
    for frame, ref in zip(video, expected, strict=True):
        assert policy(frame).steer == pytest.approx(float(ref["steer"][0]), abs=1e-6)


def test_a_trained_model_and_a_collision_model_fly_as_one_batched_policy() -> None:
    data = {"width": SIZE[1], "height": SIZE[0], "crop": None, "history": 3, "step": 2}
    steer_only = TrainedModel(mulvprl_stage(tasks=("steer",)), data, "probe", "ckpt=a.ckpt")
    with pytest.raises(MulvprlError, match=r"ckpt=a.ckpt: system 'probe' has no collision head"):
        flying_policy(steer_only)
    coll = TrainedModel(mulvprl_stage(), data, "mulvprl", "coll_ckpt=b.ckpt")
    loaded = flying_policy(steer_only, coll, streams=2)
    assert loaded.system == "probe+mulvprl_coll"
    assert loaded.frame_size == (SIZE[1], SIZE[0]) and loaded.streaming
    alone = StreamingPolicy(mulvprl_stage(), SIZE)
    video = frames(3)
    for frame in video:
        got = loaded.policy.step([frame, frame])
        assert got[0].steer == pytest.approx(got[1].steer, abs=1e-6)
        assert got[0].coll_prob == pytest.approx(alone(frame).coll_prob, abs=1e-5)


@pytest.mark.parametrize("temperature", [0.5, 1.0, 2.5])
def test_the_collision_temperature_scales_the_logit(temperature: float) -> None:
    """p_coll = sigmoid(logit / T), the calibration of mulvprl.evaluation.calibration."""
    raw = StreamingPolicy(mulvprl_stage(), SIZE)
    scaled = StreamingPolicy(mulvprl_stage(), SIZE, coll_temperature=temperature)
    for frame in frames(5):  # both see the same frames, so the same windows
        out = raw.outputs([frame])
        got = scaled(frame)
        expected = float(torch.sigmoid(out["coll"][0] / temperature))
        assert got.coll_prob == pytest.approx(expected, rel=1e-6)
        assert got.steer == float(out["steer"][0])
    for bad in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(MulvprlError, match="coll_temperature"):
            StreamingPolicy(mulvprl_stage(), SIZE, coll_temperature=bad)


def test_the_temperature_applies_to_the_collision_head_that_sets_the_speed() -> None:
    data = {"width": SIZE[1], "height": SIZE[0], "crop": None, "history": 3, "step": 2}
    steer_only = TrainedModel(mulvprl_stage(tasks=("steer",)), data, "probe", "ckpt=a.ckpt")
    coll = TrainedModel(mulvprl_stage(), data, "mulvprl", "coll_ckpt=b.ckpt")
    combined = flying_policy(steer_only, coll, coll_temperature=2.0)
    assert combined.coll_temperature == 2.0
    assert combined.policy.coll_policy.coll_temperature == 2.0
    assert combined.policy.steer_policy.coll_temperature == 1.0
    own = flying_policy(coll, coll_temperature=3.0)
    assert own.policy.coll_temperature == 3.0
    assert policy_from_trained(coll.module, data).coll_temperature == 1.0
