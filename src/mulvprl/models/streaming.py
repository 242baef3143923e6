"""How a network streams: a per-frame encoder and a window function over buffered embeddings.

A network or stage whose frames are encoded one by one says so with `stream_parts()`: the encoder
(N, 1, H, W) → (N, D) and the window function (B, T, D) → what `forward` returns for the same
frames. A streaming policy then encodes each camera frame once and keeps the embeddings. A module
whose encoder sees the whole window (3-D convolutions, ViViT) returns None; `stream_parts_of`
reads either answer, composes `nn.Sequential` containers, and logs a module that gives none.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch
from torch import nn

log = logging.getLogger(__name__)
_UNSAID: set[str] = set()  # module types already logged as saying nothing


@dataclass(frozen=True)
class StreamParts:
    """A module cut in two: `encoder` (N, 1, H, W) → (N, D) per frame, and `window` (B, T, D) →
    the module's outputs for the T frames whose embeddings it gets."""

    encoder: nn.Module
    window: Callable[[torch.Tensor], Any]

    def then(self, rest: Callable[[Any], Any]) -> StreamParts:
        """The same encoder, with `rest` applied to the window's output (a stage's heads)."""
        window = self.window
        return StreamParts(self.encoder, lambda embeddings: rest(window(embeddings)))


def stream_parts_of(module: nn.Module) -> StreamParts | None:
    """`module.stream_parts()`; None when it cannot stream or does not say (logged once per type).

    An `nn.Sequential` streams when its first module does: the rest runs after that window.
    """
    if isinstance(module, nn.Sequential) and len(module) > 0:
        first = stream_parts_of(module[0])
        return None if first is None else first.then(module[1:])
    method = getattr(module, "stream_parts", None)
    if method is None:
        name = type(module).__name__
        if name not in _UNSAID:
            _UNSAID.add(name)
            log.warning("%s defines no stream_parts(): treated as not streaming", name)
        return None
    return method()
