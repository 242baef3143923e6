"""The paper's evaluation pictures (Figs. 11–12 style) as PNG files, drawn with matplotlib.

Figures are built with `matplotlib.figure.Figure` (no pyplot, no global backend state), which
renders PNG through Agg: safe on headless machines and inside other programs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from mulvprl.evaluation.predict import SplitPredictions
from mulvprl.tasks import COLL, STEER

TRUTH, PREDICTED = "#222222", "#d62728"
DPI = 110


def steering_curves(
    predictions: SplitPredictions, path: Path, max_trajectories: int = 12, title: str = ""
) -> Path:
    """Predicted and true steering against frame index, one panel per steering trajectory."""
    steer = (predictions.task == STEER) & ~predictions.mirrored
    experiments = np.unique(predictions.experiment[steer])
    shown = experiments[:max_trajectories]
    if len(shown) == 0 or not np.isfinite(predictions.steer[steer]).all():
        return message_picture(path, "no steering predictions in this split")
    cols = min(3, len(shown))
    rows = -(-len(shown) // cols)
    fig = Figure(figsize=(4.2 * cols, 2.4 * rows + 0.6), dpi=DPI, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, sharey=True)
    for ax, experiment in zip(axes.flat, shown, strict=False):
        mine = steer & (predictions.experiment == experiment)
        order = np.argsort(predictions.index[mine])
        frame = predictions.index[mine][order]
        truth, pred = predictions.label[mine][order], predictions.steer[mine][order]
        rmse = float(np.sqrt(np.mean((pred - truth) ** 2)))
        ax.plot(frame, truth, color=TRUTH, lw=1.4, label="ground truth")
        ax.plot(frame, pred, color=PREDICTED, lw=1.1, label="prediction")
        ax.axhline(0.0, color="#bbbbbb", lw=0.6, zorder=0)
        ax.set_title(f"{predictions.trajectories[experiment]}  (RMSE {rmse:.3f})", fontsize=9)
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in axes.flat[len(shown) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("frame index")
    for ax in axes[:, 0]:
        ax.set_ylabel("steering")
    axes.flat[0].legend(fontsize=8, loc="best")
    count = f"{len(shown)} of {len(experiments)}" if len(shown) < len(experiments) else "all"
    fig.suptitle(f"{title}steering over time, {count} {predictions.split} steering trajectories")
    return save_figure(fig, path)


def steering_histogram(predictions: SplitPredictions, path: Path, title: str = "") -> Path:
    """Distributions of predicted and true steering over the split's steering samples."""
    steer = predictions.task == STEER
    if not steer.any() or not np.isfinite(predictions.steer[steer]).all():
        return message_picture(path, "no steering predictions in this split")
    truth, pred = predictions.label[steer], predictions.steer[steer]
    low, high = min(truth.min(), pred.min()), max(truth.max(), pred.max())
    bins = np.linspace(low, high, 41)
    fig = Figure(figsize=(6.4, 4.0), dpi=DPI, layout="constrained")
    ax = fig.subplots()
    # Truth filled, prediction as an outline: both stay readable where they overlap.
    ax.hist(
        truth, bins=bins, color=TRUTH, alpha=0.35, label=f"ground truth (std {truth.std():.3f})"
    )
    ax.hist(
        pred,
        bins=bins,
        histtype="step",
        lw=1.8,
        color=PREDICTED,
        label=f"prediction (std {pred.std():.3f})",
    )
    ax.set_xlabel("steering (fraction of the maximum yaw rate)")
    ax.set_ylabel("samples")
    ax.set_title(f"{title}steering distribution, {steer.sum()} {predictions.split} samples")
    ax.legend(fontsize=9)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def confusion_picture(confusion: np.ndarray, path: Path, title: str = "") -> Path:
    """The 2×2 collision confusion matrix (rows: truth), with counts and row percentages."""
    confusion = np.asarray(confusion, dtype=np.int64)
    rates = confusion / np.maximum(confusion.sum(axis=1, keepdims=True), 1)
    names = ["no collision", "collision"]
    fig = Figure(figsize=(4.8, 4.2), dpi=DPI, layout="constrained")
    ax = fig.subplots()
    image = ax.imshow(rates, cmap="Blues", vmin=0.0, vmax=1.0)
    fig.colorbar(image, ax=ax, fraction=0.046, label="fraction of the true class")
    rows, cols = np.indices(confusion.shape)
    for r, c in zip(rows.flat, cols.flat, strict=True):
        colour = "white" if rates[r, c] > 0.6 else "black"
        text = f"{confusion[r, c]}\n{100 * rates[r, c]:.1f}%"
        ax.text(c, r, text, ha="center", va="center", color=colour, fontsize=11)
    ax.set_xticks([0, 1], names)
    ax.set_yticks([0, 1], names, rotation=90, va="center")
    ax.set_xlabel("predicted (p ≥ 0.5)")
    ax.set_ylabel("true")
    accuracy = np.trace(confusion) / max(confusion.sum(), 1)
    ax.set_title(f"{title}collision, accuracy {accuracy:.3f}")
    return save_figure(fig, path)


def scatter_map(
    ax,
    points: np.ndarray,
    labels: np.ndarray,
    task: int,
    title: str,
) -> None:
    """A 2-D map coloured by label: a diverging colour scale for steering, two colours for
    collision."""
    if task == COLL:
        for value, colour, name in ((0, "#1f77b4", "no collision"), (1, "#d62728", "collision")):
            mine = labels == value
            ax.scatter(*points[mine].T, s=6, c=colour, alpha=0.7, label=name, linewidths=0)
        ax.legend(fontsize=8, markerscale=2)
    else:
        limit = max(float(np.abs(labels).max()), 1e-6)
        dots = ax.scatter(
            *points.T, s=6, c=labels, cmap="coolwarm", vmin=-limit, vmax=limit, linewidths=0
        )
        ax.figure.colorbar(dots, ax=ax, label="steering")
    ax.set_title(title, fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])


def message_picture(path: Path, text: str) -> Path:
    """A small picture saying why there is nothing to draw (keeps the set of files fixed)."""
    fig = Figure(figsize=(4.0, 1.2), dpi=DPI)
    fig.text(0.5, 0.5, text, ha="center", va="center")
    return save_figure(fig, path)


def save_figure(fig: Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path
