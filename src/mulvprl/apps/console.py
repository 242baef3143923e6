"""What `mulvprl-train` prints around the library's training: Lightning's records in Hydra's
`train.log`, no third-party notices a user cannot act on, and at the end the checkpoints with the
commands that use them."""

from __future__ import annotations

import logging
import shlex
import warnings
from pathlib import Path

log = logging.getLogger(__name__)
LIGHTNING_LOGGERS = ("lightning", "lightning.pytorch", "lightning.fabric")
# Printed by Lightning for every Trainer; the device lines once per process are enough.
DEVICE_LINES = ("GPU available:", "TPU available:", "HPU available:")
# Advertisements, and a note on the summary callback that mulvprl sets on purpose.
NOTICES = ("💡 Tip:", "Trainer already configured with model summary callbacks")


class OncePerProcess(logging.Filter):
    """Drops Lightning's notices and repeats of its device lines."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if message.startswith(NOTICES):
            return False
        if message.startswith(DEVICE_LINES):
            if message in self.seen:
                return False
            self.seen.add(message)
        return True


def route_lightning_logs() -> None:
    """Send Lightning's records through the root logger's handlers (Hydra's console and
    `train.log`) instead of Lightning's own stderr handlers, each handler filtered by
    OncePerProcess."""
    for name in LIGHTNING_LOGGERS:
        logger = logging.getLogger(name)
        for handler in list(logger.handlers):
            logger.removeHandler(handler)
        logger.propagate = True
    for handler in logging.getLogger().handlers:
        if not any(isinstance(f, OncePerProcess) for f in handler.filters):
            handler.addFilter(OncePerProcess())
    # Python warnings as records too, so that train.log has them.
    logging.captureWarnings(True)
    # Lightning's use of a torch pytree class that torch deprecates: nothing in mulvprl's hands.
    warnings.filterwarnings(
        "ignore", message=r"`isinstance\(treespec, LeafSpec\)` is deprecated", module="lightning"
    )


def pasteable(path: str | Path) -> str:
    """A path as a user can paste it: relative to the working directory when it is below it."""
    path = Path(path).resolve()
    cwd = Path.cwd().resolve()
    return str(path.relative_to(cwd)) if path.is_relative_to(cwd) else str(path)


def override(key: str, path: str | Path) -> str:
    """`key=path` for a shell (the apps read paths with `=`, mulvprl.apps.cli)."""
    return shlex.quote(f"{key}={pasteable(path)}")


def next_steps(run_dir: Path, checkpoints: dict[str, str], final: str) -> list[str]:
    """The checkpoint of every stage, then the commands that evaluate, fly and compare the run."""
    lines = ["Checkpoints:"]
    lines += [f"  {stage:<12} {pasteable(path)}" for stage, path in checkpoints.items()]
    ckpt = override("ckpt", checkpoints[final])
    lines += [
        "Next:",
        f"  mulvprl-eval {ckpt}",
        f"  mulvprl-fly {ckpt} world=corridor1",
        f"  mulvprl-compare {shlex.quote(pasteable(run_dir.parent))}",
    ]
    return lines
