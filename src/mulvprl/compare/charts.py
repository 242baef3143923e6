"""Inline SVG bar charts with error bars: no plotting library, no script, one string per chart."""

from __future__ import annotations

import math
from collections.abc import Sequence
from html import escape

import numpy as np

from mulvprl.compare.aggregate import Stat

# Colour-blind-safe palette (Okabe–Ito); a system keeps its colour across every chart of a page.
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000")
ROW = 30
BAR = 18
LABEL_CHAR = 7.2  # px per character of the 13 px label font, to size the label margin
VALUE_MARGIN = 130
PLOT_WIDTH = 320
TOP, AXIS = 8, 34


def nice_ticks(low: float, high: float, target: int = 5) -> np.ndarray:
    """Round tick values (1, 2 or 5 × 10^k apart) covering [low, high]."""
    span = high - low if high > low else max(abs(high), 1.0)
    raw = span / target
    magnitude = 10.0 ** math.floor(math.log10(raw))
    step = next(m * magnitude for m in (1, 2, 5, 10) if m * magnitude >= raw)
    start, stop = math.floor(low / step + 1e-9), math.ceil(high / step - 1e-9)
    return np.arange(start, max(stop, start + 1) + 1) * step


MAX_LABEL = 44  # characters of a row label; longer ones are cut short (the full one on hover)


def stat_of(values: Sequence[float]) -> Stat | None:
    """Mean and sample standard deviation (ddof=1) of per-seed values, as the tables give them."""
    if not values:
        return None
    array = np.asarray(values, dtype=float)
    std = float(array.std(ddof=1)) if len(array) > 1 else None
    return Stat(float(array.mean()), std, len(array))


def bar_chart(
    title: str,
    labels: list[str],
    stats: list[Stat | None],
    colours: list[str],
    decimals: int = 3,
    dots: Sequence[Sequence[float]] | None = None,
) -> str:
    """Horizontal bars of the means with ±1 std whiskers, and where given one dot per seed's
    value; a row without the metric says so."""
    mean = np.array([np.nan if s is None else s.mean for s in stats])
    std = np.array([np.nan if s is None or s.std is None else s.std for s in stats])
    spread = np.nan_to_num(std)
    points = np.array([v for row in dots or () for v in row if math.isfinite(v)], dtype=float)
    ends = np.concatenate(
        [[0.0], (mean - spread)[np.isfinite(mean)], (mean + spread)[np.isfinite(mean)], points]
    )
    ticks = nice_ticks(float(ends.min()), float(ends.max()))
    lo, hi = float(ticks[0]), float(ticks[-1])
    left = 12 + LABEL_CHAR * min(MAX_LABEL, max(len(label) for label in labels))
    width = left + PLOT_WIDTH + VALUE_MARGIN
    height = TOP + ROW * len(labels) + AXIS

    def x(value: float | np.ndarray) -> np.ndarray:
        return left + (np.asarray(value) - lo) / (hi - lo) * PLOT_WIDTH

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height}" '
        f'viewBox="0 0 {width:.0f} {height}" role="img" aria-label="{escape(title)}">'
    ]
    axis_y = TOP + ROW * len(labels)
    tick_decimals = _tick_decimals(ticks)
    for tick, tx in zip(ticks, x(ticks), strict=True):
        parts.append(f'<line x1="{tx:.1f}" y1="{TOP}" x2="{tx:.1f}" y2="{axis_y}" class="grid"/>')
        parts.append(
            f'<text x="{tx:.1f}" y="{axis_y + 16}" class="tick">{tick:.{tick_decimals}f}</text>'
        )
    parts.append(
        f'<line x1="{x(0.0):.1f}" y1="{TOP}" x2="{x(0.0):.1f}" y2="{axis_y}" class="zero"/>'
    )
    centre = left + PLOT_WIDTH / 2
    parts.append(f'<text x="{centre:.1f}" y="{axis_y + 31}" class="axis">{escape(title)}</text>')
    for i, (label, m, s, colour) in enumerate(zip(labels, mean, std, colours, strict=True)):
        cy = TOP + ROW * i + ROW / 2
        shown = label if len(label) <= MAX_LABEL else label[: MAX_LABEL - 1] + "…"
        parts.append(
            f'<text x="{left - 8:.1f}" y="{cy + 4:.1f}" class="label">'
            f"<title>{escape(label)}</title>{escape(shown)}</text>"
        )
        if not np.isfinite(m):
            parts.append(
                f'<text x="{x(0.0) + 6:.1f}" y="{cy + 4:.1f}" class="none">– not reported</text>'
            )
            continue
        x0, x1 = sorted((float(x(0.0)), float(x(m))))
        parts.append(
            f'<rect x="{x0:.1f}" y="{cy - BAR / 2:.1f}" width="{max(x1 - x0, 1):.1f}" '
            f'height="{BAR}" fill="{colour}"/>'
        )
        value = f"{m:.{decimals}f}"
        right = float(x(max(m, 0.0)))
        if np.isfinite(s):
            a, b = float(x(m - s)), float(x(m + s))
            parts.append(
                f'<path d="M{a:.1f},{cy:.1f}H{b:.1f}M{a:.1f},{cy - 6:.1f}V{cy + 6:.1f}'
                f'M{b:.1f},{cy - 6:.1f}V{cy + 6:.1f}" class="whisker"/>'
            )
            value += f" ± {s:.{decimals}f}"
            right = max(right, b)
        row = [v for v in (dots[i] if dots else ()) if math.isfinite(v)]
        for k, v in enumerate(row):
            dy = (k % 3 - 1) * 4.0  # a little apart, so that equal values still show as dots
            parts.append(
                f'<circle cx="{float(x(v)):.1f}" cy="{cy + dy:.1f}" r="3.2" class="seed"/>'
            )
        if row:
            right = max(right, float(x(max(row))))
        parts.append(f'<text x="{right + 6:.1f}" y="{cy + 4:.1f}" class="value">{value}</text>')
    parts.append("</svg>")
    return "\n".join(parts)


def _tick_decimals(ticks: np.ndarray) -> int:
    step = float(ticks[1] - ticks[0])
    return max(0, -math.floor(math.log10(step) + 1e-9))
