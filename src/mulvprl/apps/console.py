"""What `mulvprl-train` shows: stage-named progress bars, one model summary per stage, Lightning's
records in Hydra's `train.log`, no third-party notices a user cannot act on, phase timings, and
at the end the checkpoints with the commands that use them."""

from __future__ import annotations

import logging
import shlex
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from lightning.pytorch.callbacks import ModelSummary, RichProgressBar
from lightning.pytorch.utilities.model_summary.model_summary import _format_summary_table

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


class StageProgressBar(RichProgressBar):
    """Lightning's rich bar, named after the stage: `contrastive · epoch 3/3`."""

    def __init__(self, stage: str = "", **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.stage = stage

    def _get_train_description(self, current_epoch: int) -> str:
        epochs = self.trainer.max_epochs
        of = f"/{epochs}" if epochs is not None and epochs > 0 else ""
        description = f"{self.stage} · epoch {current_epoch + 1}{of}".lstrip(" ·")
        return f"{description:{len(self.validation_description)}}"


class StageSummary(ModelSummary):
    """Lightning's model summary as a log record (so it is in train.log too), named after the
    stage and without the FLOPs, which Lightning counts only for a model with an example input
    and otherwise prints as 0."""

    def __init__(self, stage: str, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.stage = stage

    def summarize(  # type: ignore[override]
        self,
        summary_data: list[tuple[str, list[str]]],
        total_parameters: int,
        trainable_parameters: int,
        model_size: float,
        total_training_modes: dict[str, int],
        total_flops: int,
        **summarize_kwargs: Any,
    ) -> None:
        columns = [column for column in summary_data if column[0] != "FLOPs"]
        table = _format_summary_table(
            total_parameters,
            trainable_parameters,
            model_size,
            total_training_modes,
            total_flops,
            *columns,
        )
        lines = [line for line in table.splitlines() if not line.endswith("Total Flops")]
        log.info(f"{self.stage}: model\n" + "\n".join(lines))


class PhaseTimer:
    """Wall-clock seconds of each phase of each stage, in the order they ran."""

    def __init__(self) -> None:
        self.phases: list[tuple[str, str, float]] = []

    @contextmanager
    def __call__(self, stage: str, phase: str) -> Iterator[None]:
        start = time.perf_counter()
        yield
        seconds = time.perf_counter() - start
        self.phases.append((stage, phase, seconds))
        log.info(f"{stage}: {phase} took {format_seconds(seconds)}")

    def lines(self) -> list[str]:
        width = max([12, *(len(stage) for stage, _, _ in self.phases)])
        return [
            f"  {stage:<{width}} {phase:<22} {format_seconds(s)}" for stage, phase, s in self.phases
        ]


def format_seconds(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    return (
        f"{minutes} min {rest:02d} s"
        if minutes < 60
        else f"{minutes // 60} h {minutes % 60:02d} min"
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
