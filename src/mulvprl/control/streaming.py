"""Streaming inference for S camera streams at once: one encoder pass per frame and stream, the
embeddings kept in one ring buffer per stream.

A window [t−kn, …, t−n, t] (k = history, n = step) is rebuilt from the buffered embeddings of
the latest k·n + 1 frames and the window function (temporal model, projectors, heads) is rerun
over its k + 1 strided embeddings, which gives the same outputs as re-encoding the whole window.
The parts come from the module's `stream_parts()` (`mulvprl.models.StreamParts`); a module that
cannot stream (or does not say) is flown by re-encoding its buffered frames, logged once per
policy. S streams (cameras, or worlds flown in lockstep) step in one batched call; S = 1 is the
single-camera `Policy` of flights, videos and drones.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import cv2
import numpy as np
import torch
from torch import nn

from mulvprl.datamodules.preprocess import Preprocess
from mulvprl.errors import MulvprlError
from mulvprl.models import StreamParts, stream_parts_of
from mulvprl.tasks import COLL_KEY, STEER_KEY

log = logging.getLogger(__name__)
WARMUPS = ("zeros", "repeat")


@dataclass(frozen=True)
class Prediction:
    """Steering in [−1, 1]-ish (+ = left) and collision probability (None: no collision head)."""

    steer: float
    coll_prob: float | None


class Policy(Protocol):
    """Camera frames in, one prediction per frame; `reset()` before a new flight or video."""

    def reset(self) -> None: ...

    def __call__(self, frame: np.ndarray) -> Prediction: ...


class BatchPolicy(Protocol):
    """`streams` independent camera streams, stepped together: one prediction per given frame.

    `step(frames, streams)` pushes frames[i] into stream streams[i] (default: every stream, in
    order) and leaves the others as they are; `reset(streams)` restarts those streams' windows.
    """

    streams: int

    def reset(self, streams: Sequence[int] | None = None) -> None: ...

    def step(
        self, frames: Sequence[np.ndarray], streams: Sequence[int] | None = None
    ) -> list[Prediction]: ...


def _max_difference(a: Mapping[str, torch.Tensor], b: Mapping[str, torch.Tensor]) -> float:
    keys = [k for k in (STEER_KEY, COLL_KEY) if k in b]
    if any(k not in a for k in keys):
        return float("inf")
    return max(float((a[k] - b[k]).abs().max()) for k in keys)


def verified_stream_parts(
    module: nn.Module, example: torch.Tensor, tolerance: float = 1e-4
) -> StreamParts | None:
    """The module's stream parts if they reproduce `forward` on `example` (B, T, 1, H, W) within
    `tolerance`, else None; says which (a module that post-processes its outputs fails the check).
    """
    name = type(module).__name__
    parts = stream_parts_of(module)
    if parts is None:
        log.info("%s has no per-frame encoder: each frame re-encodes its whole window", name)
        return None
    b, t = example.shape[:2]
    with torch.inference_mode():
        whole = module(example)
        split = parts.window(parts.encoder(example.flatten(0, 1)).unflatten(0, (b, t)))
    if _max_difference(split, whole) > tolerance:
        log.warning("%s: stream_parts() do not reproduce forward(); re-encoding windows", name)
        return None
    return parts


class StreamingPolicy:
    """Runs a trained module (eval mode) on `streams` camera streams of uint8 greyscale (or BGR)
    frames, frame by frame; a `Policy` (`__call__(frame)`) when streams = 1.

    `module(frames (B, T, 1, H, W) in [0, 1])` must return {"steer": (B,)} and optionally
    {"coll": (B,) logit}. `preprocess` resizes/crops incoming frames as the training data were;
    `warmup` fills a stream's window before k·n + 1 of its frames arrived: "zeros" (black frames,
    as the authors' flight script) or "repeat" (its first frame, the data's `start=pad` rule).
    `streaming=False` forces re-encoding the window, the reference the streaming path must equal.
    `coll_temperature` T: p_coll = sigmoid(logit / T), the collision head's calibration
    (`mulvprl.evaluation.calibration`); 1 is the head as trained.
    """

    def __init__(
        self,
        module: nn.Module,
        image_size: tuple[int, int],
        history: int = 3,
        step: int = 2,
        preprocess: Preprocess | None = None,
        warmup: str = "zeros",
        streaming: bool = True,
        check_tolerance: float = 1e-4,
        streams: int = 1,
        coll_temperature: float = 1.0,
    ) -> None:
        if not (math.isfinite(coll_temperature) and coll_temperature > 0.0):
            raise MulvprlError(f"coll_temperature={coll_temperature}: expected a finite T > 0")
        if history < 0 or step < 1:
            raise MulvprlError(f"history={history}, step={step}: expected history >= 0, step >= 1")
        if warmup not in WARMUPS:
            raise MulvprlError(f"warmup={warmup!r}: expected one of {WARMUPS}")
        if streams < 1:
            raise MulvprlError(f"streams={streams}: expected at least 1")
        self.module = module.eval()
        self.image_size = (int(image_size[0]), int(image_size[1]))
        self.history, self.step_size, self.warmup = history, step, warmup
        self.preprocess = preprocess
        self.streams = streams
        self.coll_temperature = float(coll_temperature)
        self.span = history * step + 1
        # ring position of frame t−j·n is (pos − j·n) mod span, oldest first
        self._offsets = torch.arange(history, -1, -1) * step
        self.parts = None
        if streaming:
            generator = torch.Generator().manual_seed(0)
            example = torch.rand(2, history + 1, 1, *self.image_size, generator=generator)
            self.parts = verified_stream_parts(self.module, example, check_tolerance)
        with torch.inference_mode():
            probe = self.module(torch.zeros(1, history + 1, 1, *self.image_size))
        self.has_coll = COLL_KEY in probe
        self.has_steer = STEER_KEY in probe
        zero = self._items(torch.zeros(1, 1, *self.image_size))
        self._ring = zero.expand(streams, self.span, *zero.shape[1:]).clone()
        self._pos = torch.full((streams,), -1, dtype=torch.long)
        self.frames_seen = torch.zeros(streams, dtype=torch.long)
        self._zero_item = zero[0]

    @property
    def streaming(self) -> bool:
        """True when each frame costs one encoder pass (the module's parts are known)."""
        return self.parts is not None

    @torch.inference_mode()
    def _items(self, x: torch.Tensor) -> torch.Tensor:
        """What the ring buffers hold for frames x (N,1,H,W): embeddings, or the frames."""
        return self.parts.encoder(x) if self.parts is not None else x

    def _indices(self, streams: Sequence[int] | None, count: int | None = None) -> torch.Tensor:
        if streams is None:
            index = torch.arange(self.streams)
        else:
            index = torch.as_tensor(list(streams), dtype=torch.long).reshape(-1)
            if len(index) and (index.min() < 0 or index.max() >= self.streams):
                raise MulvprlError(
                    f"streams={list(streams)}: expected indices in [0, {self.streams})"
                )
            if len(index.unique()) != len(index):
                raise MulvprlError(f"streams={list(streams)}: a stream given twice in one step")
        if count is not None and count != len(index):
            raise MulvprlError(f"{count} frames for {len(index)} streams: expected one per stream")
        return index

    def reset(self, streams: Sequence[int] | None = None) -> None:
        """Forget the past frames of these streams (default all; a new flight): their windows hold
        the warm-up again."""
        index = self._indices(streams)
        self._ring[index] = self._zero_item
        self._pos[index] = -1
        self.frames_seen[index] = 0

    def to_tensor(self, frames: Sequence[np.ndarray]) -> torch.Tensor:
        """uint8 (H, W) greyscale or (H, W, 3) BGR frames → (N, 1, H, W) float in [0, 1]."""
        pixels = np.stack([self._pixels(frame) for frame in frames])
        return torch.from_numpy(pixels).float().div_(255.0).unsqueeze(1)

    def _pixels(self, frame: np.ndarray) -> np.ndarray:
        frame = np.asarray(frame)
        if frame.ndim == 3 and frame.shape[2] == 3:
            frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        if self.preprocess is not None and frame.ndim == 2:
            frame = self.preprocess.apply(frame)
        if frame.shape != self.image_size:
            raise MulvprlError(
                f"frame of shape {frame.shape}: expected (H, W)={self.image_size}, the size the "
                "policy was trained at (greyscale, or BGR with 3 channels)"
            )
        return frame

    @torch.inference_mode()
    def outputs(
        self, frames: Sequence[np.ndarray], streams: Sequence[int] | None = None
    ) -> dict[str, torch.Tensor]:
        """Push frames[i] into stream streams[i]; the module's raw outputs, {task: (N,)}, for the
        windows that end at them."""
        index = self._indices(streams, len(frames))
        items = self._items(self.to_tensor(frames))
        if self.warmup == "repeat":
            first = self.frames_seen[index] == 0
            self._ring[index[first]] = items[first, None]
        pos = (self._pos[index] + 1) % self.span
        self._pos[index] = pos
        self._ring[index, pos] = items
        self.frames_seen[index] += 1
        windows = self._ring[index[:, None], (pos[:, None] - self._offsets) % self.span]
        return dict(self.parts.window(windows) if self.parts is not None else self.module(windows))

    def step(
        self, frames: Sequence[np.ndarray], streams: Sequence[int] | None = None
    ) -> list[Prediction]:
        """One prediction per frame: frames[i] is the next frame of stream streams[i]."""
        out = self.outputs(frames, streams)
        n = len(frames)
        if COLL_KEY in out:
            coll = torch.sigmoid(out[COLL_KEY] / self.coll_temperature).tolist()
        else:
            coll = [None] * n
        # A collision-only system (an ablation without RegProj) steers nothing: 0.
        steer = out[STEER_KEY].tolist() if STEER_KEY in out else [0.0] * n
        return [Prediction(steer=s, coll_prob=c) for s, c in zip(steer, coll, strict=True)]

    def __call__(self, frame: np.ndarray) -> Prediction:
        """The next frame of the only stream."""
        if self.streams != 1:
            raise MulvprlError(f"streams={self.streams}: step(frames) takes one frame per stream")
        return self.step([frame])[0]


class CombinedPolicy:
    """Steering of one policy, collision probability of another (as the paper flew the
    steering-only baselines); both see every frame. Batched (`step`) when both are."""

    def __init__(self, steer: Policy | BatchPolicy, coll: Policy | BatchPolicy) -> None:
        self.steer_policy, self.coll_policy = steer, coll

    @property
    def streams(self) -> int:
        return self.steer_policy.streams

    def reset(self, streams: Sequence[int] | None = None) -> None:
        if streams is None:
            self.steer_policy.reset()
            self.coll_policy.reset()
        else:
            self.steer_policy.reset(streams)
            self.coll_policy.reset(streams)

    def step(
        self, frames: Sequence[np.ndarray], streams: Sequence[int] | None = None
    ) -> list[Prediction]:
        steer = self.steer_policy.step(frames, streams)
        coll = self.coll_policy.step(frames, streams)
        return [_combined(s, c) for s, c in zip(steer, coll, strict=True)]

    def __call__(self, frame: np.ndarray) -> Prediction:
        return _combined(self.steer_policy(frame), self.coll_policy(frame))


def _combined(steer: Prediction, coll: Prediction) -> Prediction:
    if coll.coll_prob is None:
        raise MulvprlError("coll_ckpt: the collision policy has no collision head")
    return Prediction(steer=steer.steer, coll_prob=coll.coll_prob)
