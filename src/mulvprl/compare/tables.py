"""The comparison as text: display cells shared by Markdown and HTML, and a machine-readable CSV."""

from __future__ import annotations

import csv
import io
import math

from mulvprl.compare.aggregate import (
    FPS,
    FRAMES_HASH,
    Comparison,
    Group,
    Stat,
    metric_label,
    short_frame_set,
)
from mulvprl.compare.runs import Run

MISSING = "–"
CAPTION = (
    "Test-split metrics, mean ± sample standard deviation (ddof=1) over the seeds of each "
    "system and dataset; n = number of seeds (a single value when n = 1, and (n=k) where only "
    "k seeds report a metric); – = the system has no such output (e.g. no collision head)."
)


def format_stat(stat: Stat | None, n: int, decimals: int = 3) -> str:
    """`mean ± std`, or the value alone for one seed; says when fewer seeds than the group's n."""
    if stat is None:
        return MISSING
    text = _number(stat.mean, decimals)
    if stat.std is not None:
        text += f" ± {_number(stat.std, decimals)}"
    return text if stat.n == n else f"{text} (n={stat.n})"


def format_count(values: tuple[int, ...], unit: float, suffix: str, decimals: int) -> str:
    """A parameter count or size, e.g. `1.98 M`; a range where the seeds disagree."""
    if not values:
        return MISSING
    low, high = (f"{v / unit:.{decimals}f}" for v in (values[0], values[-1]))
    return f"{low} {suffix}" if low == high else f"{low}–{high} {suffix}"


def _number(value: float, decimals: int) -> str:
    return "nan" if math.isnan(value) else f"{value:.{decimals}f}"


def display_table(comparison: Comparison) -> tuple[list[str], list[list[str]]]:
    """Column titles and one row of display cells per group, in the paper's column order."""
    header = ["system", "data"]
    header += ["overrides"] if comparison.has_variants else []
    header += ["n", "params", *(metric_label(m) for m in comparison.metrics)]
    header += ["fps"] if comparison.has_fps else []
    header += ["model size"] if comparison.has_model_bytes else []
    header += [TEST_FRAMES] if comparison.has_mixed_frame_sets else []
    return header, [_display_row(comparison, g) for g in comparison.groups]


TEST_FRAMES = "test frames"
FRAMES_WARNING = "Warning: not every run was scored on the same test frames."


def _display_row(comparison: Comparison, group: Group) -> list[str]:
    row = [group.system, group.data]
    row += [group.variant or MISSING] if comparison.has_variants else []
    row += [str(group.n), format_count(group.params, 1e6, "M", 2)]
    row += [format_stat(group.stats.get(m), group.n) for m in comparison.metrics]
    row += [format_stat(group.stats.get(FPS), group.n, decimals=1)] if comparison.has_fps else []
    if comparison.has_model_bytes:
        row += [format_count(group.model_bytes, 1e6, "MB", 1)]
    if comparison.has_mixed_frame_sets:
        row += [", ".join(short_frame_set(h) for h in group.frame_sets)]
    return row


FAILED_HEADER = ["path", "system", "data", "seed", "problem and progress"]
TEXT_COLUMNS = frozenset(
    {"system", "data", "overrides", "path", "problem and progress", TEST_FRAMES}
)


def failed_rows(runs: list[Run]) -> list[list[str]]:
    return [
        [
            str(r.path),
            r.system,
            r.data,
            MISSING if r.seed is None else str(r.seed),
            r.describe_problem(),
        ]
        for r in runs
    ]


def render_markdown(comparison: Comparison) -> str:
    header, rows = display_table(comparison)
    sources = ", ".join(f"`{s}`" for s in comparison.sources)
    lines = [f"# Comparison of {sum(g.n for g in comparison.groups)} finished runs", ""]
    lines += [f"Runs found under {sources}.", "", CAPTION, ""]
    if warnings := comparison.frame_set_warnings():
        lines += [f"> **{FRAMES_WARNING}**", *(f"> - {w}" for w in warnings), ""]
    lines += _markdown_table(header, rows) if rows else ["No finished run was found."]
    lines += ["", f"## Failed or unfinished runs ({len(comparison.failed)})", ""]
    if comparison.failed:
        lines += _markdown_table(FAILED_HEADER, failed_rows(comparison.failed))
    else:
        lines += ["None: every run wrote its metrics.json."]
    return "\n".join(lines) + "\n"


def _markdown_table(header: list[str], rows: list[list[str]]) -> list[str]:
    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in cells) + " |"

    align = ["---" if c in TEXT_COLUMNS else "--:" for c in header]
    return [line(header), "|" + "|".join(align) + "|", *(line(r) for r in rows)]


def render_csv(comparison: Comparison) -> str:
    """One rectangular table: a `finished` row per group with raw numbers (mean, std and n per
    metric), then one row per failed, unfinished or corrupt run, with its path and problem."""
    keys = [*comparison.metrics, FPS]
    header = ["status", "system", "data", "overrides", "n", "seeds", "params/total"]
    header += ["params/trainable", "model/bytes", FRAMES_HASH]
    header += [f"{k}_{part}" for k in keys for part in ("mean", "std", "n")]
    header += ["path", "problem"]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for g in comparison.groups:
        row: list[object] = ["finished", g.system, g.data, g.variant, g.n]
        row += [";".join("" if s is None else str(s) for s in g.seeds)]
        row += [";".join(map(str, v)) for v in (g.params, g.trainable, g.model_bytes)]
        row += [";".join(g.frame_sets)]
        for key in keys:
            stat = g.stats.get(key)
            row += (
                ["", "", 0]
                if stat is None
                else [stat.mean, "" if stat.std is None else stat.std, stat.n]
            )
        writer.writerow([*row, ";".join(map(str, g.paths)), ""])
    width = len(header)
    for r in comparison.failed:
        row = [r.status, r.system, r.data, r.variant, "", "" if r.seed is None else r.seed]
        writer.writerow([*row, *[""] * (width - len(row) - 2), str(r.path), r.describe_problem()])
    return buffer.getvalue()
