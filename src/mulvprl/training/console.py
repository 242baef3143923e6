"""What a training shows while it runs: stage-named progress bars, one model summary per stage as
a log record, the wall-clock time of each phase, and at the end of each stage one line that says
whether it learned (its validation metrics beside the trivial references)."""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from lightning.pytorch.callbacks import ModelSummary, RichProgressBar
from lightning.pytorch.utilities import rank_zero_only
from lightning.pytorch.utilities.model_summary.model_summary import _format_summary_table

log = logging.getLogger(__name__)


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


# Above this share of the validation split's long free views called a collision, the head reads
# free views as walls: of the seal's trainings with this share stored, the two above it are
# the two with the most test false alarms, its worst seed included, and the others are at or
# below 0.003 (docs/experiments/explore_last_seal.md, the per-seed table).
FREE_VIEW_ALARM_WARNING = 0.01


def validation_line(stage: str, metrics: dict[str, float]) -> tuple[str, bool]:
    """`<stage>: val ...`: a policy's steering RMSE and collision accuracy beside their trivial
    references (NavigationMetrics' `*_constant`, `*_majority`), each task no better than its
    reference marked `not learned`, and its free-view false alarms, marked where above
    FREE_VIEW_ALARM_WARNING; val/loss for a stage without policy metrics. Also whether all is
    well: every task measured beat its reference, and free views are not read as collisions."""
    parts, learned = [], True
    rmse, constant = metrics.get("val/steer_rmse"), metrics.get("val/steer_rmse_constant")
    if rmse is not None:
        text = f"steer RMSE {rmse:.3f}"
        if constant is not None:
            text += f" (constant {constant:.3f})"
            if rmse >= constant:
                text += ": not learned"
                learned = False
        parts.append(text)
    acc, majority = metrics.get("val/coll_acc"), metrics.get("val/coll_acc_majority")
    if acc is not None:
        text = f"collision accuracy {acc:.3f}"
        if majority is not None:
            if f"{acc:.3f}" == f"{majority:.3f}":
                text += " = majority"
            else:
                text += f" (majority {majority:.3f})"
            if acc <= majority:
                text += ": not learned"
                learned = False
        parts.append(text)
    alarms = metrics.get("val/coll_false_alarm_free")
    if alarms is not None:
        text = f"free-view false alarms {alarms:.3f}"
        if alarms > FREE_VIEW_ALARM_WARNING:
            text += ": reads free views as collisions (a slow flight)"
            learned = False
        parts.append(text)
    if not parts:
        loss = metrics.get("val/loss")
        parts.append("not validated" if loss is None else f"val loss {loss:.4g}")
        return f"{stage}: {parts[0]}", learned
    return f"{stage}: val " + ", ".join(parts), learned


@rank_zero_only
def log_validation(stage: str, metrics: dict[str, float]) -> None:
    """The stage's `validation_line`, as a warning when a task did not beat its reference or
    the collision output reads free views as collisions."""
    line, learned = validation_line(stage, metrics)
    if learned:
        log.info(line)
    else:
        log.warning(line)
