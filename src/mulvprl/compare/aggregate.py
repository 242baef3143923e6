"""Group finished runs by (system, data, variant) and summarise each metric over seeds."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mulvprl.compare.runs import Run

# Paper-style order (Tables 2–4): steering, collision, then the trivial references.
DEFAULT_METRICS = (
    "test/steer_rmse",
    "test/steer_eva",
    "test/steer_acc_0.1",
    "test/coll_acc",
    "test/coll_f1",
    "test/steer_rmse_constant",
    "test/coll_acc_majority",
)
FPS = "inference/fps"
FRAMES_HASH = "test/frames_hash"
# The frame set of a run from before the test frames were recorded: not known to be the others'.
UNRECORDED = "unrecorded"
MODEL_BYTES = "model/bytes"
PARAMS = "params/total"
TRAINABLE = "params/trainable"

LABELS = {
    "test/steer_rmse": "steer RMSE",
    "test/steer_eva": "EVA",
    "test/coll_acc": "coll acc",
    "test/coll_precision": "precision",
    "test/coll_recall": "recall",
    "test/coll_f1": "F1",
    "test/steer_rmse_constant": "RMSE (constant)",
    "test/coll_acc_majority": "acc (majority)",
    FPS: "fps",
    MODEL_BYTES: "model bytes",
}


def metric_label(key: str) -> str:
    """The column title of a metric key: the paper's name where it has one."""
    return LABELS.get(key, key.removeprefix("test/").removeprefix("steer_"))


def metric_key(name: str) -> str:
    """A metric named on the command line, with or without its `test/` prefix."""
    return name if "/" in name else f"test/{name}"


@dataclass(frozen=True)
class Stat:
    """Mean and sample standard deviation (ddof=1) of one metric over the runs that have it;
    `std` is None when only one run has it."""

    mean: float
    std: float | None
    n: int


@dataclass(frozen=True)
class Group:
    """The runs of one system on one dataset with the same result-changing overrides."""

    system: str
    data: str
    variant: str
    seeds: tuple[int | None, ...]
    paths: tuple[Path, ...]
    stats: dict[str, Stat]
    params: tuple[int, ...]
    trainable: tuple[int, ...]
    model_bytes: tuple[int, ...]
    # The distinct fingerprints of the test frames its runs were scored on (one, normally).
    frame_sets: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return len(self.paths)


def summarise(values: np.ndarray, present: np.ndarray) -> list[Stat | None]:
    """Per column of `values` (runs × metrics): mean and ddof=1 std over the rows where `present`.

    A metric present but NaN stays NaN (a diverged seed must show, not vanish)."""
    count = present.sum(axis=0)
    masked = np.where(present, values, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = masked.sum(axis=0) / count
        squares = np.where(present, (values - mean) ** 2, 0.0).sum(axis=0)
        std = np.sqrt(squares / (count - 1))
    return [
        None if c == 0 else Stat(float(m), float(s) if c > 1 else None, int(c))
        for m, s, c in zip(mean, std, count, strict=True)
    ]


def aggregate(runs: Sequence[Run], metrics: Sequence[str] = DEFAULT_METRICS) -> list[Group]:
    """One Group per (system, data, variant) of the finished runs, sorted by data then system."""
    keys = [*metrics, FPS]
    buckets: dict[tuple[str, str, str], list[Run]] = {}
    for run in runs:
        if run.metrics is not None:
            buckets.setdefault((run.system, run.data, run.variant), []).append(run)
    groups = []
    for (system, data, variant), members in sorted(buckets.items(), key=_group_order):
        members.sort(key=lambda r: (r.seed is None, r.seed or 0, str(r.path)))
        cells = [[r.metrics.get(k) for k in keys] for r in members]
        present = np.array([[_is_number(v) for v in row] for row in cells], dtype=bool)
        values = np.array([[float(v) if _is_number(v) else np.nan for v in row] for row in cells])
        stats = {k: s for k, s in zip(keys, summarise(values, present), strict=True) if s}
        groups.append(
            Group(
                system=system,
                data=data,
                variant=variant,
                seeds=tuple(r.seed for r in members),
                paths=tuple(r.path for r in members),
                stats=stats,
                params=_distinct(members, PARAMS),
                trainable=_distinct(members, TRAINABLE),
                model_bytes=_distinct(members, MODEL_BYTES),
                frame_sets=tuple(sorted({_frame_set(r) for r in members})),
            )
        )
    return groups


def _frame_set(run: Run) -> str:
    value = run.metrics.get(FRAMES_HASH)
    return value if isinstance(value, str) and value else UNRECORDED


def _group_order(item: tuple[tuple[str, str, str], list[Run]]) -> tuple[str, str, str]:
    (system, data, variant), _ = item
    return data, system, variant


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _distinct(runs: Sequence[Run], key: str) -> tuple[int, ...]:
    """Sizes are the same for every seed of a system; several values mean something differs."""
    return tuple(sorted({int(r.metrics[key]) for r in runs if _is_number(r.metrics.get(key))}))


@dataclass(frozen=True)
class Comparison:
    """Everything the three outputs show: the groups, the runs without results, the columns."""

    groups: list[Group]
    failed: list[Run]
    metrics: tuple[str, ...]
    sources: tuple[Path, ...]

    @property
    def has_variants(self) -> bool:
        return any(g.variant for g in self.groups)

    @property
    def has_fps(self) -> bool:
        return any(FPS in g.stats for g in self.groups)

    @property
    def has_model_bytes(self) -> bool:
        return any(g.model_bytes for g in self.groups)

    def frame_set_warnings(self) -> list[str]:
        """One line per dataset whose runs were not all scored on the same test frames."""
        lines = []
        for data in dict.fromkeys(g.data for g in self.groups):
            groups = [g for g in self.groups if g.data == data]
            sets = sorted({h for g in groups for h in g.frame_sets})
            if len(sets) < 2:
                continue
            members = "; ".join(
                f"{short_frame_set(h)}: " + ", ".join(label(g) for g in groups if h in g.frame_sets)
                for h in sets
            )
            lines.append(
                f"{data}: the runs were scored on {len(sets)} different sets of test frames "
                f"({members}); only rows with the same test frames compare."
            )
        return lines

    @property
    def has_mixed_frame_sets(self) -> bool:
        return bool(self.frame_set_warnings())


def label(group: Group) -> str:
    """A group's name in notes: its system, and its overrides if any."""
    return f"{group.system} [{group.variant}]" if group.variant else group.system


def short_frame_set(frame_set: str) -> str:
    """The first 8 hex digits of a fingerprint (as git abbreviates), or UNRECORDED."""
    return frame_set if frame_set == UNRECORDED else frame_set[:8]


def build_comparison(
    runs: Sequence[Run], sources: Sequence[Path], metrics: Sequence[str] = DEFAULT_METRICS
) -> Comparison:
    """Fps has its own column; a metric named twice is shown once."""
    columns = tuple(dict.fromkeys(m for m in metrics if m != FPS))
    return Comparison(
        groups=aggregate(runs, columns),
        failed=[r for r in runs if r.metrics is None],
        metrics=columns,
        sources=tuple(sources),
    )
