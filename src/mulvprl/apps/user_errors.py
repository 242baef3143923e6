"""What the apps print for a user's mistake: the one line of a MulvprlError, also when a library
(Hydra's instantiate) wrapped it, an OSError on a named file, or a config mistake that OmegaConf
or Hydra raised, named by its key; then exit with status 1. Anything else is a bug and raises."""

from __future__ import annotations

import difflib
import inspect
import re
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from hydra.errors import ConfigCompositionException, InstantiationException
from hydra.utils import get_object
from omegaconf import DictConfig
from omegaconf.errors import (
    ConfigAttributeError,
    ConfigKeyError,
    InterpolationToMissingValueError,
    MissingMandatoryValue,
    ValidationError,
)

from mulvprl.errors import MulvprlError


def find_user_error(error: BaseException) -> MulvprlError | None:
    """The MulvprlError behind `error`, also when a library (Hydra's instantiate) wrapped it; an
    OSError on a named file (unwritable, full, not a folder) is the user's too, and so is a
    mistake in the config that OmegaConf or Hydra raised (`config_error`)."""
    seen: set[int] = set()
    current: BaseException | None = error
    while current is not None and id(current) not in seen:
        if isinstance(current, MulvprlError):
            return current
        if isinstance(current, OSError) and current.filename is not None:
            return MulvprlError(f"{current.filename}: {current.strerror or current}")
        user_error = config_error(current)
        if user_error is not None:
            return user_error
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return None


def config_error(error: BaseException) -> MulvprlError | None:
    """One line naming the key for a config mistake: a `???` value not given, a value of the wrong
    type, a misspelt key on the command line (`trainer.max_epoch=3`, or `+trainer.max_epoch=3`
    that reaches the Trainer); None for any other error."""
    if isinstance(error, MissingMandatoryValue | InterpolationToMissingValueError):
        # an interpolation names the key it refers to only in its message
        missing = re.search(r"Missing mandatory value: (\S+)", str(error.msg))
        key = missing.group(1) if missing else error.full_key
        return MulvprlError(f"{key}: no value given (expected {key}=... on the command line)")
    if isinstance(error, ValidationError):
        return MulvprlError(f"{error.full_key}: {str(error.msg).splitlines()[0]}")
    cause = error.__cause__
    if isinstance(error, ConfigCompositionException) and isinstance(
        cause, ConfigKeyError | ConfigAttributeError
    ):
        return _unknown_key(cause.full_key, cause.parent_node)
    if isinstance(error, InstantiationException) and isinstance(cause, TypeError):
        return _unexpected_argument(str(error), str(cause))
    return None


def _unknown_key(key: str, parent: Any) -> MulvprlError:
    """`key` is in no config file: an argument the node's `_target_` takes can be added with `+`,
    another one is misspelt."""
    name = key.rsplit(".", 1)[-1]
    prefix = key[: -len(name)]
    target = parent.get("_target_") if isinstance(parent, DictConfig) else None
    takes = _arguments(target) if isinstance(target, str) else None
    if takes is not None and name in takes[1]:
        return MulvprlError(
            f"{key}: not in the config files; +{key}=... adds it ({takes[0]} takes it)"
        )
    known = [
        *(parent.keys() if isinstance(parent, DictConfig) else ()),
        *(takes[1] if takes else ()),
    ]
    what = f"not an argument of {takes[0]}" if takes else "no such setting"
    return MulvprlError(f"{key}: {what}{_did_you_mean(name, known, prefix)}")


def _unexpected_argument(message: str, type_error: str) -> MulvprlError | None:
    """A key of a config node that its `_target_` does not take (Hydra's InstantiationException
    of a TypeError); None for a TypeError raised inside the target."""
    argument = re.search(r"unexpected keyword argument '(\w+)'", type_error)
    target = re.search(r"target '([^']+)'", message)
    takes = _arguments(target.group(1)) if argument and target else None
    if argument is None or takes is None or argument.group(1) in takes[1]:
        return None
    node = re.search(r"full_key: (\S+)", message)
    prefix = f"{node.group(1)}." if node else ""
    return MulvprlError(
        f"{prefix}{argument.group(1)}: not an argument of {takes[0]}"
        + _did_you_mean(argument.group(1), takes[1], prefix)
    )


def _arguments(target: str) -> tuple[str, list[str]] | None:
    """The name of `target` (a dotted name) and the keyword arguments it takes; None when they
    are unknown or it takes any."""
    try:
        called = get_object(target)
        signature = inspect.signature(called)
    except Exception:  # not importable, or no signature: nothing to compare with
        return None
    kinds = [p.kind for p in signature.parameters.values()]
    if inspect.Parameter.VAR_KEYWORD in kinds:
        return None
    named = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    arguments = [p.name for p in signature.parameters.values() if p.kind in named]
    return getattr(called, "__qualname__", target), arguments


def _did_you_mean(name: str, known: list[str], prefix: str) -> str:
    close = difflib.get_close_matches(name, [k for k in known if k != "_target_"], n=1)
    return f" (did you mean {prefix}{close[0]}?)" if close else ""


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
