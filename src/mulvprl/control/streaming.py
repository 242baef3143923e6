"""Streaming inference: one encoder pass per camera frame, embeddings kept in a ring buffer.

A window [t−kn, …, t−n, t] (k = history, n = step) is rebuilt from the buffered embeddings of
the latest k·n + 1 frames and the temporal model is rerun over its k + 1 strided embeddings, which
gives the same outputs as re-encoding the whole window. Systems whose parts are not exposed are
flown by re-encoding their buffered frames every time, so every system flies.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import cv2
import numpy as np
import torch
from torch import nn

from mulvprl.datamodules.preprocess import Preprocess
from mulvprl.errors import MulvprlError
from mulvprl.models import DeepExplorerNet, FrameSequenceEncoder, ProspectiveBackbone, SupervisedNet

log = logging.getLogger(__name__)
WARMUPS = ("zeros", "repeat")
WindowFn = Callable[[torch.Tensor], Mapping[str, torch.Tensor]]


@dataclass(frozen=True)
class Prediction:
    """Steering in [−1, 1]-ish (+ = left) and collision probability (None: no collision head)."""

    steer: float
    coll_prob: float | None


class Policy(Protocol):
    """Camera frames in, one prediction per frame; `reset()` before a new flight or video."""

    def reset(self) -> None: ...

    def __call__(self, frame: np.ndarray) -> Prediction: ...


@dataclass(frozen=True)
class StreamParts:
    """A system cut in two: a per-frame encoder (N,1,H,W)→(N,D) and the rest (B,T,D)→outputs."""

    encoder: nn.Module
    window: WindowFn


def _sequence_split(seq: nn.Module | None) -> tuple[nn.Module, WindowFn] | None:
    """(per-frame encoder, rest) of a sequence encoder whose wiring is known."""
    if isinstance(seq, ProspectiveBackbone):
        return seq.encoder, seq.project
    if isinstance(seq, FrameSequenceEncoder):
        return seq.encoder, seq.temporal
    return None


def find_stream_parts(module: nn.Module) -> StreamParts | None:
    """The encoder / rest split of the systems whose wiring is known, else None.

    Covers a stage with `backbone` and `heads` (MulVPRL and its ablations; one-stage nets on a
    FrameSequenceEncoder; linear probes on a contrastive encoder's `state`), a SupervisedNet on a
    FrameSequenceEncoder (DroNet, PilotNet, ...), and a DeepExplorerNet, as the module itself or
    one of its children. Anything else (3-D convolutions, ViViT) has no split. The caller checks
    the split against `forward`, so a module that post-processes its outputs is not fooled.
    """
    backbone, heads = getattr(module, "backbone", None), getattr(module, "heads", None)
    if isinstance(backbone, nn.Module) and isinstance(heads, nn.Module):
        if getattr(module, "head_input", "output") == "state":
            backbone = getattr(backbone, "sequence_encoder", None)
        split = _sequence_split(backbone)
        if split is not None:
            encoder, rest = split
            return StreamParts(encoder, lambda e: heads(rest(e)))
    for part in (module, *module.children()):
        if isinstance(part, SupervisedNet):
            split = _sequence_split(part.sequence_encoder)
            if split is not None:
                encoder, rest = split
                return StreamParts(encoder, lambda e, h=part.heads, r=rest: h(r(e)))
        if isinstance(part, DeepExplorerNet):
            net = part
            return StreamParts(
                net.encoder,
                lambda e, n=net: {"steer": n.head(e[:, -1], n.predictor(n.temporal(e)))},
            )
    return None


def _max_difference(a: Mapping[str, torch.Tensor], b: Mapping[str, torch.Tensor]) -> float:
    keys = [k for k in ("steer", "coll") if k in b]
    if any(k not in a for k in keys):
        return float("inf")
    return max(float((a[k] - b[k]).abs().max()) for k in keys)


class StreamingPolicy:
    """Runs a trained module (eval mode) frame by frame on uint8 greyscale (or BGR) frames.

    `module(frames (B, T, 1, H, W) in [0, 1])` must return {"steer": (B,)} and optionally
    {"coll": (B,) logit}. `preprocess` resizes/crops incoming frames as the training data were;
    `warmup` fills the window before k·n + 1 frames arrived: "zeros" (black frames, as the
    authors' flight script) or "repeat" (the first frame, the data's `start=pad` rule).
    `streaming=False` forces re-encoding the window, the reference the streaming path must equal.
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
    ) -> None:
        if history < 0 or step < 1:
            raise MulvprlError(f"history={history}, step={step}: expected history >= 0, step >= 1")
        if warmup not in WARMUPS:
            raise MulvprlError(f"warmup={warmup!r}: expected one of {WARMUPS}")
        self.module = module.eval()
        self.image_size = (int(image_size[0]), int(image_size[1]))
        self.history, self.step, self.warmup = history, step, warmup
        self.preprocess = preprocess
        self.span = history * step + 1
        # ring position of frame t−j·n is (pos − j·n) mod span, oldest first
        self._offsets = torch.arange(history, -1, -1) * step
        self.parts = find_stream_parts(module) if streaming else None
        if self.parts is not None and not self._parts_agree(check_tolerance):
            log.warning("%s: parts do not reproduce forward(); re-encoding windows", type(module))
            self.parts = None
        with torch.inference_mode():
            probe = self.module(torch.zeros(1, history + 1, 1, *self.image_size))
        self.has_coll = "coll" in probe
        self.has_steer = "steer" in probe
        self._zero_item = self._item(torch.zeros(1, 1, *self.image_size))
        self.reset()

    @property
    def streaming(self) -> bool:
        """True when each frame costs one encoder pass (the parts of the system are known)."""
        return self.parts is not None

    def _parts_agree(self, tolerance: float) -> bool:
        """A system that post-processes its outputs would not match its split: check once."""
        generator = torch.Generator().manual_seed(0)
        frames = torch.rand(2, self.history + 1, 1, *self.image_size, generator=generator)
        with torch.inference_mode():
            whole = self.module(frames)
            b, t = frames.shape[:2]
            split = self.parts.window(self.parts.encoder(frames.flatten(0, 1)).unflatten(0, (b, t)))
        return _max_difference(split, whole) <= tolerance

    @torch.inference_mode()
    def _item(self, x: torch.Tensor) -> torch.Tensor:
        """What the ring buffer holds for frame(s) x (N,1,H,W): embeddings, or the frames."""
        return self.parts.encoder(x) if self.parts is not None else x

    def reset(self) -> None:
        """Forget the past frames (a new flight): the window holds the warm-up again."""
        self._ring = self._zero_item.expand(self.span, *self._zero_item.shape[1:]).clone()
        self._pos = -1
        self.frames_seen = 0

    def to_tensor(self, frame: np.ndarray) -> torch.Tensor:
        """uint8 (H, W) greyscale or (H, W, 3) BGR frame → (1, 1, H, W) float in [0, 1]."""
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
        return torch.from_numpy(np.ascontiguousarray(frame)).float().div_(255.0)[None, None]

    @torch.inference_mode()
    def outputs(self, frame: np.ndarray) -> dict[str, torch.Tensor]:
        """Push one frame, return the module's raw outputs for the window that ends at it."""
        item = self._item(self.to_tensor(frame))[0]
        if self.frames_seen == 0 and self.warmup == "repeat":
            self._ring[:] = item
        self._pos = (self._pos + 1) % self.span
        self._ring[self._pos] = item
        self.frames_seen += 1
        window = self._ring[(self._pos - self._offsets) % self.span].unsqueeze(0)
        return dict(self.parts.window(window) if self.parts is not None else self.module(window))

    def __call__(self, frame: np.ndarray) -> Prediction:
        out = self.outputs(frame)
        coll = float(torch.sigmoid(out["coll"][0])) if "coll" in out else None
        # A collision-only system (an ablation without RegProj) steers nothing: 0.
        steer = float(out["steer"][0]) if "steer" in out else 0.0
        return Prediction(steer=steer, coll_prob=coll)


class CombinedPolicy:
    """Steering of one policy, collision probability of another (as the paper flew the
    steering-only baselines); both see every frame."""

    def __init__(self, steer: Policy, coll: Policy) -> None:
        self.steer_policy, self.coll_policy = steer, coll

    def reset(self) -> None:
        self.steer_policy.reset()
        self.coll_policy.reset()

    def __call__(self, frame: np.ndarray) -> Prediction:
        steer = self.steer_policy(frame).steer
        coll = self.coll_policy(frame).coll_prob
        if coll is None:
            raise MulvprlError("coll_ckpt: the collision policy has no collision head")
        return Prediction(steer=steer, coll_prob=coll)


def policy_from_trained(
    module: nn.Module, data: Mapping, warmup: str = "zeros", streaming: bool = True
) -> StreamingPolicy:
    """The streaming policy of a trained system, from its run config's `data` node (frame size,
    crop, history, step), so it sees frames exactly as its training data were made."""
    try:
        width, height = int(data["width"]), int(data["height"])
        crop = data.get("crop")
        preprocess = Preprocess(
            width, height, None if crop is None else tuple(int(c) for c in crop)
        )
        history, step = int(data["history"]), int(data["step"])
    except (KeyError, TypeError) as error:
        raise MulvprlError(f"run config data: missing or invalid key ({error})") from None
    return StreamingPolicy(
        module,
        preprocess.output_size,
        history=history,
        step=step,
        preprocess=preprocess,
        warmup=warmup,
        streaming=streaming,
    )
