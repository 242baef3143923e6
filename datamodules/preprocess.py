"""Per-dataset image preprocessing: greyscale, INTER_AREA resize, optional crop (SPEC §4).

A data config's `width`, `height` and `crop` are the one source of the frames' size: the
datamodule, the networks' input size (`${input_size:${data}}` in the model configs), evaluation,
export and flight all derive it through `data_preprocess`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from mulvprl.errors import DatasetError, MulvprlError

from .images import read_grey

# Bump when the pixels produced for the same key change, so old frame caches are not reused.
_VERSION = 1


@dataclass(frozen=True)
class Preprocess:
    """Resize every frame to (width, height), then keep rows r0:r1 and columns c0:c1 of `crop`."""

    width: int
    height: int
    crop: Sequence[int] | None = None

    def __post_init__(self) -> None:
        # Config values arrive as any int-likes and sequences (OmegaConf's ListConfig).
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        if self.crop is not None:
            object.__setattr__(self, "crop", tuple(int(c) for c in self.crop))
        if self.width < 1 or self.height < 1:
            raise MulvprlError(f"width/height: got {self.width}x{self.height} (expected > 0)")
        if self.crop is not None:
            r0, r1, c0, c1 = self.crop
            if not (0 <= r0 < r1 <= self.height and 0 <= c0 < c1 <= self.width):
                raise MulvprlError(
                    f"crop: (r0, r1, c0, c1)={tuple(self.crop)} does not fit the resized "
                    f"{self.width}x{self.height} image"
                )

    @property
    def output_size(self) -> tuple[int, int]:
        """(H, W) of the frames this produces."""
        if self.crop is None:
            return self.height, self.width
        r0, r1, c0, c1 = self.crop
        return r1 - r0, c1 - c0

    def key(self) -> str:
        """Stable identity of the produced pixels (part of the frame cache key)."""
        crop = "" if self.crop is None else "-crop{}:{},{}:{}".format(*self.crop)
        return f"v{_VERSION}-grey-area-{self.width}x{self.height}{crop}"

    def decode(self, path: Path) -> np.ndarray:
        """The raw greyscale image (H0, W0) uint8, as DroNet reads it."""
        return read_grey(path)

    def apply(self, image: np.ndarray) -> np.ndarray:
        """Resize (skipped when the size already matches) and crop one raw greyscale image."""
        if image.shape != (self.height, self.width):
            image = cv2.resize(image, (self.width, self.height), interpolation=cv2.INTER_AREA)
        if self.crop is not None:
            r0, r1, c0, c1 = self.crop
            image = image[r0:r1, c0:c1]
        return np.ascontiguousarray(image)

    def load_experiment(
        self,
        frames: Iterable[Path],
        experiment: str,
        map_fn: Callable = map,
        chunk: int = 256,
    ) -> Iterator[np.ndarray]:
        """Preprocessed frames of one experiment in order, as (n, H, W) chunks of bounded memory.

        `map_fn` may be a thread pool's map: OpenCV releases the GIL while decoding. Frames of
        different raw sizes in one experiment are an error, since one of them is likely wrong.
        """
        paths = list(frames)
        reference: tuple[tuple[int, int], Path] | None = None
        for begin in range(0, len(paths), chunk):
            part = paths[begin : begin + chunk]
            loaded = list(map_fn(self._load, part))
            for (shape, _), path in zip(loaded, part, strict=True):
                if reference is None:
                    reference = (shape, path)
                elif shape != reference[0]:
                    raise DatasetError(
                        f"{experiment}: frames of different sizes, {_wh(reference[0])} "
                        f"({reference[1].name}) and {_wh(shape)} ({path.name})"
                    )
            yield np.stack([image for _, image in loaded])

    def _load(self, path: Path) -> tuple[tuple[int, int], np.ndarray]:
        raw = self.decode(path)
        return raw.shape, self.apply(raw)


def data_preprocess(data: Mapping[str, Any]) -> Preprocess:
    """The preprocessing a data config describes (its `width`, `height`, `crop`); its
    `output_size` is the (H, W) the networks are built for."""
    try:
        return Preprocess(data["width"], data["height"], data.get("crop"))
    except (KeyError, TypeError, ValueError) as error:
        raise MulvprlError(f"data: width, height or crop missing or invalid ({error})") from None


def _wh(shape: tuple[int, int]) -> str:
    return f"{shape[1]}x{shape[0]}"
