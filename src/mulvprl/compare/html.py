"""The comparison as one self-contained HTML page: inline CSS and SVG, no script, no network."""

from __future__ import annotations

from html import escape

from mulvprl.compare.aggregate import Comparison
from mulvprl.compare.charts import PALETTE, bar_chart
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

STYLE = """
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; color: #1b1b1b;
       margin: 2rem auto; max-width: 1400px; padding: 0 1rem; }
h1 { font-size: 1.5rem; } h2 { font-size: 1.2rem; margin-top: 2rem; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; margin: 0.5rem 0 1rem; font-variant-numeric: tabular-nums; }
th, td { border-bottom: 1px solid #ddd; padding: 0.3rem 0.55rem; text-align: right; }
td { white-space: nowrap; } .failed td:last-child { white-space: normal; }
th { background: #f3f3f3; border-bottom: 2px solid #999; }
td.text, th.text { text-align: left; }
tr:hover td { background: #f7fbff; }
.failed td { background: #fff4f2; }
.warning { background: #fff4e0; border-left: 4px solid #d08000; padding: 0.4rem 0.8rem;
           max-width: 60rem; }
p.note, figcaption { color: #444; max-width: 60rem; }
h3 { font-size: 1.05rem; margin: 1.2rem 0 0; }
.charts { display: flex; flex-wrap: wrap; gap: 0 2.5rem; }
figure { margin: 0.8rem 0 1.2rem; max-width: 620px; }
svg text { font: 13px system-ui, sans-serif; fill: #1b1b1b; }
svg .label { text-anchor: end; } svg .tick, svg .axis { text-anchor: middle; }
svg .tick { font-size: 11px; fill: #555; } svg .none { fill: #777; font-style: italic; }
svg .grid { stroke: #e4e4e4; } svg .zero { stroke: #555; }
svg .whisker { stroke: #1b1b1b; stroke-width: 1.5; fill: none; }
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
            f"<{tag}{' class=text' if h in TEXT_COLUMNS else ''}>{escape(v)}</{tag}>"
            for h, v in zip(header, values, strict=True)
        )

    body = "\n".join(f"<tr>{cells('td', r)}</tr>" for r in rows)
    head = f"<thead><tr>{cells('th', header)}</tr></thead>"
    table = f"<table class='{css}'>\n{head}\n<tbody>\n{body}\n</tbody>\n</table>"
    return f"<div class='scroll'>\n{table}\n</div>"


def _charts(comparison: Comparison) -> list[str]:
    """Per dataset, one chart per metric that some system reports; colours follow the system."""
    systems = sorted({g.system for g in comparison.groups})
    colour = {s: PALETTE[i % len(PALETTE)] for i, s in enumerate(systems)}
    out = []
    for data in dict.fromkeys(g.data for g in comparison.groups):
        groups = [g for g in comparison.groups if g.data == data]
        labels = [f"{g.system} [{g.variant}]" if g.variant else g.system for g in groups]
        figures = []
        for key, name, better in CHARTS:
            stats = [g.stats.get(key) for g in groups]
            if all(s is None for s in stats):
                continue
            seeds = ", ".join(f"{label}: n={g.n}" for label, g in zip(labels, groups, strict=True))
            chart = bar_chart(name, labels, stats, [colour[g.system] for g in groups])
            caption = (
                f"<b>{escape(name)} on the {escape(data)} test split</b> ({better}). "
                "Bars: mean over the seeds of each system; whiskers: ±1 sample standard "
                f"deviation (ddof=1), none when a system has one seed. Seeds: {escape(seeds)}."
            )
            figures.append(f"<figure>\n{chart}\n<figcaption>{caption}</figcaption>\n</figure>")
        if figures:
            out += [f"<h3>{escape(data)}</h3>", "<div class='charts'>", *figures, "</div>"]
    return ["<h2>Charts</h2>", *out] if out else []
