"""User-facing errors: each carries one line that names the file or key and what was expected."""

import numbers
from typing import Any


class MulvprlError(Exception):
    """Base class; the command-line apps print these as one line and exit non-zero."""


class DatasetError(MulvprlError):
    """A dataset folder, label file, image or frame cache is missing or malformed."""


class CheckpointError(MulvprlError):
    """A checkpoint is missing, truncated, or belongs to another system or input size."""


def integer(value: Any, key: str, low: int) -> int:
    """`value` when it is an integer >= `low` (a bool or 2.5 is none), else a MulvprlError naming
    `key`: for the config values that the library takes."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise MulvprlError(f"{key}={value!r}: expected an integer >= {low}")
    return int(value)
