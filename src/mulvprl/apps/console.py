"""What the apps print around the library's work: Lightning's records in Hydra's log file
(`train.log`, `eval.log`, `fly.log`), no third-party notices a user cannot act on, and at the end
of a training the checkpoints with the commands that use them, as this shell can run them."""

from __future__ import annotations

import logging
import os
import shlex
import shutil
import sys
import warnings
from pathlib import Path

log = logging.getLogger(__name__)
LIGHTNING_LOGGERS = ("lightning", "lightning.pytorch", "lightning.fabric")
# Printed by Lightning for every Trainer; the device lines once per process are enough.
DEVICE_LINES = ("GPU available:", "TPU available:", "HPU available:")
# Advertisements, and a note on the summary callback that mulvprl sets on purpose.
NOTICES = ("💡 Tip:", "Trainer already configured with model summary callbacks")
# Lightning's records about what mulvprl chose and says itself (the device, the seed, the end of
# a fit, the checkpoint tested): in the log file, not on the console, where the end of a fit is
# written into the last line of the progress bar.
FILE_ONLY = (
    *DEVICE_LINES,
    "Seed set to",
    "`Trainer.fit` stopped:",
    "Restoring states from the checkpoint path",
    "Loaded model weights from the checkpoint",
)


class OncePerProcess(logging.Filter):
    """Drops Lightning's notices and repeats of its device lines; on a console handler
    (`console=True`) also the FILE_ONLY records."""

    def __init__(self, console: bool = False) -> None:
        super().__init__()
        self.console = console
        self.seen: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if message.startswith(NOTICES):
            return False
        if self.console and record.name.startswith(LIGHTNING_LOGGERS):
            return not message.startswith(FILE_ONLY)
        if message.startswith(DEVICE_LINES):
            if message in self.seen:
                return False
            self.seen.add(message)
        return True


def route_lightning_logs() -> None:
    """Send Lightning's records through the root logger's handlers (Hydra's console and
    `train.log`) instead of Lightning's own stderr handlers, each handler filtered by
    OncePerProcess (the console's also drops the FILE_ONLY records)."""
    for name in LIGHTNING_LOGGERS:
        logger = logging.getLogger(name)
        for handler in list(logger.handlers):
            logger.removeHandler(handler)
        logger.propagate = True
    for handler in logging.getLogger().handlers:
        if not any(isinstance(f, OncePerProcess) for f in handler.filters):
            handler.addFilter(OncePerProcess(console=not isinstance(handler, logging.FileHandler)))
    # Python warnings as records too, so that train.log has them.
    logging.captureWarnings(True)
    drop_third_party_warnings()


def drop_third_party_warnings() -> None:
    """Warnings of Lightning's that a user cannot act on."""
    # Lightning's use of a torch pytree class that torch deprecates: nothing in mulvprl's hands.
    warnings.filterwarnings(
        "ignore", message=r"`isinstance\(treespec, LeafSpec\)` is deprecated", module="lightning"
    )
    # Not so here: a resumed stage's CSV logger keeps its rows (mulvprl.training.loggers).
    warnings.filterwarnings(
        "ignore", message=r"Experiment logs directory .* exists and is not empty. Previous log"
    )


def pasteable(path: str | Path) -> str:
    """A path as a user can paste it: relative to the working directory when it is below it."""
    path = Path(path).resolve()
    cwd = Path.cwd().resolve()
    return str(path.relative_to(cwd)) if path.is_relative_to(cwd) else str(path)


def override(key: str, path: str | Path) -> str:
    """`key=path` for a shell (the apps read paths with `=`, mulvprl.apps.cli)."""
    return shlex.quote(f"{key}={pasteable(path)}")


def command(app: str) -> str:
    """`app` (an entry point, `mulvprl-eval`) as this shell runs it: the bare name where PATH
    finds the environment's own (an activated venv), else its path (`.venv/bin/mulvprl-eval`)."""
    script = Path(sys.executable).parent / app
    found = shutil.which(app)
    if not script.is_file() or (found is not None and os.path.samefile(found, script)):
        return app
    return shlex.quote(pasteable(script))


# What a flight of a system without a collision head needs in its place (docs/flight.md).
COLL_CKPT = "COLL_CKPT"


def next_steps(
    run_dir: Path, checkpoints: dict[str, str], final: str, collision: bool = True
) -> list[str]:
    """The checkpoint of every stage, then the commands that evaluate, fly and compare the run;
    without a `collision` head the flight takes one from another run (`coll_ckpt=`)."""
    lines = ["Checkpoints:"]
    lines += [f"  {stage:<12} {pasteable(path)}" for stage, path in checkpoints.items()]
    ckpt = override("ckpt", checkpoints[final])
    fly = f"{command('mulvprl-fly')} {ckpt} world=corridor1"
    if not collision:
        fly += f" coll_ckpt={COLL_CKPT}"
    lines += [
        "Next:",
        f"  {command('mulvprl-eval')} {ckpt}",
        f"  {fly}",
        f"  {command('mulvprl-compare')} {shlex.quote(pasteable(run_dir.parent))}",
    ]
    if not collision:
        lines.append(
            f"  ({COLL_CKPT}: this system has no collision head; the flight's speed comes from "
            "the head/best.ckpt of one that has, e.g. MulVPRL's: outputs/runs/mulvprl/sim/default/"
            "head/best.ckpt after mulvprl-train)"
        )
    return lines
