"""What every Hydra app does before its body runs: paths with `=` in the command line, and a
one-line error for an output folder that cannot be written."""

from __future__ import annotations

import functools
import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from mulvprl.errors import MulvprlError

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
            return hydra_main()

        return main

    return decorate


def check_writable(folder: str | Path, hint: str = "") -> None:
    """Create `folder` and write a file in it, or raise a one-line MulvprlError naming it and,
    with `hint`, the setting that chooses it."""
    folder = Path(folder)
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
        try:
            check_writable(str(OmegaConf.select(config, key)), hint)
        except MulvprlError as error:
            print(f"error: {error}", file=sys.stderr)
            sys.exit(1)
