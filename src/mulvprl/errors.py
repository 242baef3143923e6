"""User-facing errors: each carries one line that names the file or key and what was expected."""

import sys
from collections.abc import Iterator
from contextlib import contextmanager


class MulvprlError(Exception):
    """Base class; the command-line apps print these as one line and exit non-zero."""


class DatasetError(MulvprlError):
    """A dataset folder, label file, image or frame cache is missing or malformed."""


class CheckpointError(MulvprlError):
    """A checkpoint is missing, truncated, or belongs to another system or input size."""


def find_user_error(error: BaseException) -> "MulvprlError | None":
    """The MulvprlError behind `error`, also when a library (Hydra's instantiate) wrapped it; an
    OSError on a named file (unwritable, full, not a folder) is the user's too."""
    seen: set[int] = set()
    current: BaseException | None = error
    while current is not None and id(current) not in seen:
        if isinstance(current, MulvprlError):
            return current
        if isinstance(current, OSError) and current.filename is not None:
            return MulvprlError(f"{current.filename}: {current.strerror or current}")
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return None


@contextmanager
def exit_on_user_error() -> Iterator[None]:
    """In the apps: print a user error as its one line and exit with status 1; re-raise bugs."""
    try:
        yield
    except Exception as error:
        user_error = find_user_error(error)
        if user_error is None:
            raise
        print(f"error: {user_error}", file=sys.stderr)
        sys.exit(1)
