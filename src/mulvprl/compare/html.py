"""The comparison as one self-contained HTML page: inline CSS and SVG, no script, no network."""

from __future__ import annotations

import json
from html import escape
from pathlib import Path
from typing import Any

from mulvprl.compare.aggregate import UNRECORDED, Comparison, Group, short_frame_set
from mulvprl.compare.charts import PALETTE, bar_chart, stat_of
from mulvprl.compare.runs import METRICS_FILE
from mulvprl.compare.tables import (
    CAPTION,
    FAILED_HEADER,
    FRAMES_WARNING,
    TEXT_COLUMNS,
    display_table,
    failed_rows,
)

# (metric, what the bars show, which way is better)
CHARTS = (
    ("test/steer_rmse", "steering RMSE", "lower is better"),
    ("test/steer_eva", "steering explained variance (EVA)", "higher is better"),
    ("test/coll_acc", "collision accuracy", "higher is better"),
)
# The same for flight runs (mulvprl-fly): a suite's scores, or a single flight's numbers.
FLIGHT_CHARTS = (
    ("suite/success", "suite success (share of flights)", "higher is better"),
    ("suite/progress", "suite progress (share of the way)", "higher is better"),
    ("suite/collisions_per_km", "suite collisions per km", "lower is better"),
    ("flight/reached_end", "reached the end (share of flights)", "higher is better"),
    ("flight/progress_m", "flight progress (m)", "higher is better"),
    ("flight/collision", "collided (share of flights)", "lower is better"),
)

STYLE = """
*, *::before, *::after { box-sizing: border-box; }
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; color: #1b1b1b;
       margin: 2rem auto; max-width: 1400px; padding: 0 1rem; }
h1 { font-size: 1.5rem; } h2 { font-size: 1.2rem; margin-top: 2rem; }
/* a wide table scrolls inside its own box; the page itself never scrolls sideways */
.scroll { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; margin: 0.5rem 0 1rem; font-variant-numeric: tabular-nums; }
th, td { border-bottom: 1px solid #ddd; padding: 0.3rem 0.55rem; text-align: right; }
td { white-space: nowrap; }
td.text { white-space: normal; overflow-wrap: anywhere; min-width: 9rem; max-width: 26rem; }
.failed td:last-child { white-space: normal; min-width: 16rem; }
th { background: #f3f3f3; border-bottom: 2px solid #999; }
td.text, th.text { text-align: left; }
tr:hover td { background: #f7fbff; }
.failed td { background: #fff4f2; }
.warning { background: #fff4e0; border-left: 4px solid #d08000; padding: 0.4rem 0.8rem;
           max-width: 60rem; overflow-wrap: anywhere; }
p.note, figcaption { color: #444; max-width: 60rem; overflow-wrap: anywhere; }
code { overflow-wrap: anywhere; }
h3 { font-size: 1.05rem; margin: 1.2rem 0 0; overflow-wrap: anywhere; }
.charts { display: grid; gap: 0 2.5rem;
          grid-template-columns: repeat(auto-fill, minmax(min(100%, 520px), 1fr)); }
figure { margin: 0.8rem 0 1.2rem; min-width: 0; }
svg { max-width: 100%; height: auto; }
svg text { font: 13px system-ui, sans-serif; fill: #1b1b1b; }
svg .label { text-anchor: end; } svg .tick, svg .axis { text-anchor: middle; }
svg .tick { font-size: 11px; fill: #555; } svg .none { fill: #777; font-style: italic; }
svg .grid { stroke: #e4e4e4; } svg .zero { stroke: #555; }
svg .whisker { stroke: #1b1b1b; stroke-width: 1.5; fill: none; }
svg .seed { fill: #fff; stroke: #1b1b1b; stroke-width: 1.2; }
code { background: #f3f3f3; padding: 0 0.2rem; }
"""


def render_html(comparison: Comparison) -> str:
    header, rows = display_table(comparison)
    sources = ", ".join(f"<code>{escape(str(s))}</code>" for s in comparison.sources)
    finished = sum(g.n for g in comparison.groups)
    body = [
        f"<h1>Comparison of {finished} finished runs</h1>",
        f"<p class='note'>Runs found under {sources}.</p>",
        f"<p class='note'>{escape(CAPTION)}</p>",
        *_frame_set_warning(comparison),
        _table(header, rows) if rows else "<p>No finished run was found.</p>",
        *_charts(comparison),
        f"<h2>Failed or unfinished runs ({len(comparison.failed)})</h2>",
        _table(FAILED_HEADER, failed_rows(comparison.failed), css="failed")
        if comparison.failed
        else "<p>None: every run wrote its metrics.json.</p>",
    ]
    return (
        "<!DOCTYPE html>\n<html lang='en'>\n<head>\n<meta charset='utf-8'>\n"
        f"<title>mulvprl comparison</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )


def _frame_set_warning(comparison: Comparison) -> list[str]:
    warnings = comparison.frame_set_warnings()
    if not warnings:
        return []
    items = "".join(f"<li>{escape(w)}</li>" for w in warnings)
    return [f"<div class='warning'><b>{escape(FRAMES_WARNING)}</b>\n<ul>{items}</ul></div>"]


def _table(header: list[str], rows: list[list[str]], css: str = "") -> str:
    def cells(tag: str, values: list[str]) -> str:
        return "".join(
            f"<{tag} class=text>{_breakable(v)}</{tag}>"
            if h in TEXT_COLUMNS
            else f"<{tag}>{escape(v)}</{tag}>"
            for h, v in zip(header, values, strict=True)
        )

    body = "\n".join(f"<tr>{cells('td', r)}</tr>" for r in rows)
    head = f"<thead><tr>{cells('th', header)}</tr></thead>"
    table = f"<table class='{css}'>\n{head}\n<tbody>\n{body}\n</tbody>\n</table>"
    return f"<div class='scroll'>\n{table}\n</div>"


def _breakable(text: str) -> str:
    """Escaped, with a line-break opportunity after each comma and slash (overrides, paths)."""
    return escape(text).replace(",", ",<wbr>").replace("/", "/<wbr>")


def _charts(comparison: Comparison) -> list[str]:
    """Per dataset, one chart per metric that some system reports, each over runs scored on the
    same frames only: test metrics per set of test frames (`test/frames_hash`), flights per
    flight `data` (a world, or a suite with its worlds' hash and flight seeds). Colours follow
    the system."""
    systems = sorted({g.system for g in comparison.groups})
    colour = {s: PALETTE[i % len(PALETTE)] for i, s in enumerate(systems)}
    out = []
    for data in dict.fromkeys(g.data for g in comparison.groups):
        groups = [g for g in comparison.groups if g.data == data]
        sets: dict[tuple[str, ...], list[Group]] = {}
        for g in groups:
            sets.setdefault(g.frame_sets, []).append(g)
        figures = []
        for frame_sets, members in sets.items():
            frames = _frames_name(frame_sets)
            for key, name, better in CHARTS:
                stats = [g.stats.get(key) for g in members]
                if all(s is None for s in stats):
                    continue
                title = f"{name}, test frames {frames}"
                chart = bar_chart(
                    title, _labels(members), stats, [colour[g.system] for g in members]
                )
                caption = (
                    f"<b>{escape(name)} on the {escape(data)} test split, runs scored on test "
                    f"frames {escape(frames)} only</b> ({better}). Bars: mean over the seeds of "
                    "each system; whiskers: ±1 sample standard deviation (ddof=1), none when a "
                    f"system has one seed. Seeds: {escape(_seeds(members))}."
                )
                figures.append(_figure(chart, caption))
        figures += _flight_figures(data, groups, colour)
        if figures:
            note = []
            if len(sets) > 1:
                note = [
                    f"<p class='note'>These runs were scored on {len(sets)} different sets of "
                    "test frames: each set has its own charts, as only runs scored on the same "
                    "frames compare.</p>"
                ]
            out += [f"<h3>{escape(data)}</h3>", *note, "<div class='charts'>", *figures, "</div>"]
    return ["<h2>Charts</h2>", *out] if out else []


def _frames_name(frame_sets: tuple[str, ...]) -> str:
    if len(frame_sets) > 1:
        return "mixed (" + ", ".join(short_frame_set(h) for h in frame_sets) + ")"
    return short_frame_set(frame_sets[0]) if frame_sets else UNRECORDED


def _labels(groups: list[Group]) -> list[str]:
    return [f"{g.system} [{g.variant}]" if g.variant else g.system for g in groups]


def _seeds(groups: list[Group]) -> str:
    return ", ".join(f"{label}: n={g.n}" for label, g in zip(_labels(groups), groups, strict=True))


def _figure(chart: str, caption: str) -> str:
    return f"<figure>\n{chart}\n<figcaption>{caption}</figcaption>\n</figure>"


def _flight_figures(data: str, groups: list[Group], colour: dict[str, str]) -> list[str]:
    """Charts of flight runs (metrics `suite/*` or `flight/*`): per system the mean over its
    runs, with a dot per run (a training seed of a suite, a flight seed of a single flight).
    `data` names the flights, so every run charted together flew the same ones."""
    figures = []
    for key, name, better in FLIGHT_CHARTS:
        values = [_run_values(g, key) for g in groups]
        if not any(values):
            continue
        members = [g for g, v in zip(groups, values, strict=True) if v]
        rows = [v for v in values if v]
        chart = bar_chart(
            f"{name}, {data}",
            _labels(members),
            [stat_of(v) for v in rows],
            [colour[g.system] for g in members],
            decimals=2,
            dots=rows,
        )
        runs = ", ".join(
            f"{label}: n={len(v)}" for label, v in zip(_labels(members), rows, strict=True)
        )
        caption = (
            f"<b>{escape(name)} on the flights of {escape(data)}</b> ({better}); only runs "
            "that flew these flights (the same worlds and flight seeds) are charted together. "
            "Bars: mean over the runs of each system; whiskers: ±1 sample standard deviation "
            f"(ddof=1); dots: one per run (seed). Runs: {escape(runs)}."
        )
        figures.append(_figure(chart, caption))
    return figures


def _run_values(group: Group, key: str) -> list[float]:
    """`key` of each of the group's runs, read from its metrics.json (the groups keep only the
    tabulated metrics); runs without it are left out."""
    values = []
    for path in group.paths:
        value = _run_metrics(path).get(key)
        if isinstance(value, int | float) and not isinstance(value, bool):
            values.append(float(value))
    return values


def _run_metrics(path: Path) -> dict[str, Any]:
    try:
        metrics = json.loads((Path(path) / METRICS_FILE).read_text())
    except (OSError, ValueError):
        return {}
    return metrics if isinstance(metrics, dict) else {}
