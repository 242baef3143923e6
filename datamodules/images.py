"""One frame from disk, greyscale; a truncated or corrupt file is an error that names it.

libjpeg decodes a truncated JPEG's missing part as flat grey and only warns ("Premature end of
JPEG file", without the file name), so the end markers are checked before decoding: a JPEG ends
with EOI (FF D9), a PNG with its IEND chunk. Entropy-coded JPEG data never holds FF D9, so a file
cut anywhere after its header lacks it.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from mulvprl.errors import DatasetError

JPEG_START, JPEG_END = b"\xff\xd8", b"\xff\xd9"
PNG_START, PNG_END = b"\x89PNG\r\n\x1a\n", b"IEND\xaeB`\x82"
TAIL = 32  # bytes searched for the end marker: some writers pad after it


def read_grey(path: Path) -> np.ndarray:
    """The greyscale image (H, W) uint8 of `path`, as cv2.imread(IMREAD_GRAYSCALE) reads it."""
    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError as error:
        raise DatasetError(f"{path}: cannot read image ({error.strerror})") from None
    head, tail = data[:8].tobytes(), data[-TAIL:].tobytes()
    if head.startswith(JPEG_START) and JPEG_END not in tail:
        raise DatasetError(f"{path}: truncated JPEG (no end-of-image marker FF D9)")
    if head.startswith(PNG_START) and PNG_END not in tail:
        raise DatasetError(f"{path}: truncated PNG (no IEND chunk)")
    image = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE) if data.size else None
    if image is None:
        raise DatasetError(f"{path}: cannot decode image (corrupt or not an image)")
    return image
