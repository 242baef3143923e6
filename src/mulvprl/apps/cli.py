"""What every Hydra app does around its body: paths with `=` in the command line, one-line errors
for mistakes in the config (a misspelt key, a `???` value) and for an output folder that cannot
be written, and the removal of the folders a failed run created."""

from __future__ import annotations

import functools
import os
import re
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import CompactHydraException
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from mulvprl.apps.user_errors import find_user_error
from mulvprl.errors import MulvprlError
from mulvprl.run_dir import discard_failed_start

_OVERRIDE = re.compile(r"^(~|\+\+|\+)?[A-Za-z_][\w.\-/@]*=")
# Hydra's own options that take the next argument as their value.
_OPTIONS_WITH_VALUE = frozenset(
    {"-c", "--cfg", "-p", "--package", "-cp", "--config-path", "-cn", "--config-name"}
    | {"-cd", "--config-dir", "--experimental-rerun"}
)
_MULTIRUN = frozenset({"-m", "--multirun"})
# Values that are Hydra syntax, not paths: interpolations, lists, dicts, quoted strings, and
# sweep functions with keyword arguments such as range(start=1,stop=4).
_HYDRA_SYNTAX = re.compile(r"^(['\"\[{]|\w+\(.*\)$)|\$\{")


def quote_path_values(args: list[str]) -> list[str]:
    """`key=value` overrides whose value holds `=` (run folders are named `seed=1`, ...), quoted
    so that Hydra's override parser reads the value as one string instead of rejecting it.

    With --multirun, commas separate sweep choices unless they belong to an existing path (run
    folders with several overrides are named `seed=1,trainer.max_epochs=3`)."""
    multirun = any(arg in _MULTIRUN for arg in args)
    quoted, skip_next = [], False
    for arg in args:
        if skip_next or not _OVERRIDE.match(arg):
            skip_next = arg in _OPTIONS_WITH_VALUE
            quoted.append(arg)
            continue
        key, value = arg.split("=", 1)
        if "=" not in value or _HYDRA_SYNTAX.search(value):
            quoted.append(arg)
            continue
        choices = _sweep_choices(value) if multirun else [value]
        if not all(_quotable(choice) for choice in choices):
            quoted.append(arg)
            continue
        quoted.append(f"{key}=" + ",".join(_quote(choice) for choice in choices))
    return quoted


def _sweep_choices(value: str) -> list[str]:
    parts, choices, start = value.split(","), [], 0
    while start < len(parts):
        end = next(
            (e for e in range(len(parts), start, -1) if Path(",".join(parts[start:e])).exists()),
            start + 1,
        )
        choices.append(",".join(parts[start:end]))
        start = end
    return choices


def _quotable(text: str) -> bool:
    return "'" not in text or '"' not in text


def _quote(text: str) -> str:
    quote = "'" if "'" not in text else '"'
    return f"{quote}{text}{quote}"


def hydra_app(config_name: str) -> Callable[[Callable[[DictConfig], Any]], Callable[[], Any]]:
    """`hydra.main` on mulvprl's configs, reading paths with `=` in the command line."""

    def decorate(body: Callable[[DictConfig], Any]) -> Callable[[], Any]:
        hydra_main = hydra.main(
            version_base="1.3", config_path="pkg://mulvprl.conf", config_name=config_name
        )(body)

        @functools.wraps(body)
        def main() -> Any:
            sys.argv[1:] = quote_path_values(sys.argv[1:])
            with config_errors_as_one_line():
                return hydra_main()

        return main

    return decorate


@contextmanager
def config_errors_as_one_line() -> Iterator[None]:
    """Hydra prints an error of the config as a traceback, or with a misleading hint ("use
    +trainer.max_epoch=3" for a misspelt key); with HYDRA_FULL_ERROR it raises it here instead,
    where a user's mistake becomes one line and Hydra's other messages are printed as it would."""
    previous = os.environ.get("HYDRA_FULL_ERROR")
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        yield
    except Exception as error:
        user_error = find_user_error(error)
        if user_error is not None:
            print(f"error: {user_error}", file=sys.stderr)
            sys.exit(1)
        if not isinstance(error, CompactHydraException):
            raise
        print(error, file=sys.stderr)
        if isinstance(error.__cause__, OmegaConfBaseException):
            print(error.__cause__, file=sys.stderr)
        sys.exit(1)
    finally:
        if previous is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = previous


def check_writable(folder: str | Path, hint: str = "") -> Path | None:
    """Create `folder` and write a file in it, or raise a one-line MulvprlError naming it and,
    with `hint`, the setting that chooses it. Returns the topmost folder it created (None: there
    was one), for `discarded_if_failed`."""
    folder = Path(folder)
    absolute = folder.absolute()
    created = next((p for p in reversed((absolute, *absolute.parents)) if not p.exists()), None)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        blocker = next(
            (p for p in (folder, *folder.parents) if p.exists() and not p.is_dir()), None
        )
        reason = f"{blocker} is a file" if blocker else error.strerror or type(error).__name__
        where = f"; set {hint} to a writable folder" if hint else ""
        raise MulvprlError(f"{folder}: cannot write the output folder ({reason}){where}") from None
    return created


@contextmanager
def discarded_if_failed(
    folder: str | Path, created: Path | None, own: Iterable[str]
) -> Iterator[None]:
    """Around an app's body: when it raises, remove the app's `own` entries of `folder`, and
    `folder` up to `created` (the topmost folder that `check_writable` created for it) where that
    leaves them empty. A folder that was there before is left as it is."""
    try:
        yield
    except Exception:
        if created is not None:
            discard_failed_start(Path(folder).absolute(), created.parent, own)
        raise


# Run folder -> the topmost folder that OutputFolderCheck created for it in this process.
_CREATED_RUN_FOLDERS: dict[Path, Path | None] = {}


def created_run_folder(folder: str | Path) -> Path | None:
    """The topmost folder that OutputFolderCheck created for Hydra's run folder `folder`."""
    return _CREATED_RUN_FOLDERS.get(Path(folder).absolute())


class OutputFolderCheck(Callback):
    """Checks the run (or sweep) folder before Hydra creates it and writes its config and log into
    it, so that an unwritable one is a one-line error instead of Hydra's traceback. `hint` names
    the setting that chooses the folder."""

    def __init__(self, hint: str = "") -> None:
        self.hint = hint

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._check(config, "hydra.run.dir", self.hint)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._check(config, "hydra.sweep.dir", self.hint)

    @staticmethod
    def _check(config: DictConfig, key: str, hint: str) -> None:
        HydraConfig.instance().set_config(config)  # for ${hydra:...}, as Hydra does next anyway
        folder = str(OmegaConf.select(config, key))
        try:
            _CREATED_RUN_FOLDERS[Path(folder).absolute()] = check_writable(folder, hint)
        except MulvprlError as error:
            print(f"error: {error}", file=sys.stderr)
            sys.exit(1)
