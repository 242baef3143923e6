"""2-D UMAP / t-SNE maps of the learned representations (paper Fig. 12).

umap-learn and scikit-learn are the optional extra `mulvprl[viz]`: they are imported only here,
only when a map is drawn, and a missing one is a one-line `MissingExtraError`.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mulvprl.errors import MulvprlError
from mulvprl.evaluation.pictures import DPI, message_picture, save_figure, scatter_map
from mulvprl.evaluation.predict import SplitPredictions
from mulvprl.tasks import COLL, COLL_KEY, STEER, STEER_KEY

METHODS = {"umap": ("umap", "umap-learn", "UMAP"), "tsne": ("sklearn", "scikit-learn", "t-SNE")}
# (projection, task whose samples are shown, panel title): paper Fig. 12's two representations.
PANELS = (
    (STEER_KEY, STEER, "regression-aware (steer projection)\nsteering samples, colour = steering"),
    (COLL_KEY, COLL, "classification-aware (coll projection)\ncollision samples, colour = label"),
)


class MissingExtraError(MulvprlError):
    """An optional dependency (the `viz` extra) is not installed."""


def require_extra(method: str) -> None:
    """Raise the one-line MissingExtraError when `method`'s library cannot be imported."""
    if method not in METHODS:
        raise MulvprlError(f"maps: unknown method {method!r}; expected one of {list(METHODS)}")
    module, package, _ = METHODS[method]
    try:
        __import__(module)
    except ImportError:
        raise MissingExtraError(
            f"{method} map needs {package}: pip install 'mulvprl[viz]' (or pip install {package})"
        ) from None


def embed_2d(points: np.ndarray, method: str, seed: int = 0) -> np.ndarray:
    """(N, D) → (N, 2) with UMAP or t-SNE, on cosine distances (the projections are unit
    vectors compared by cosine similarity in training)."""
    require_extra(method)
    points = np.asarray(points, dtype=np.float32)
    if method == "umap":
        import umap

        neighbours = max(2, min(15, len(points) - 1))
        options = {"n_neighbors": neighbours, "metric": "cosine", "random_state": seed}
        # umap-learn >= 0.6 warns unless told which layout pipeline to use: the classic one.
        if "compatibility_layout" in inspect.signature(umap.UMAP).parameters:
            options["compatibility_layout"] = True
        reducer = umap.UMAP(n_jobs=1, init="random", **options)
        return reducer.fit_transform(points)
    from sklearn.manifold import TSNE

    perplexity = float(min(30.0, max(2.0, (len(points) - 1) / 3)))
    tsne = TSNE(
        n_components=2, metric="cosine", perplexity=perplexity, init="pca", random_state=seed
    )
    return tsne.fit_transform(points)


def representation_map(
    predictions: SplitPredictions,
    path: Path,
    method: str,
    max_points: int = 3000,
    seed: int = 0,
    title: str = "",
) -> Path:
    """One figure with a 2-D map per representation the system has, coloured by label.

    At most `max_points` samples per panel (a seeded random subset), so t-SNE stays fast.
    """
    require_extra(method)
    panels = [p for p in PANELS if p[0] in predictions.projections]
    if not panels:
        return message_picture(path, "this system gives no per-task projections to map")
    rng = np.random.default_rng(seed)
    fig = Figure(figsize=(5.2 * len(panels), 4.6), dpi=DPI, layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(panels)))
    for ax, (name, task, panel_title) in zip(axes, panels, strict=True):
        chosen = np.flatnonzero(predictions.task == task)
        if len(chosen) < 5:
            ax.set_axis_off()
            ax.set_title(f"{panel_title}\n(too few samples)", fontsize=10)
            continue
        if len(chosen) > max_points:
            chosen = np.sort(rng.choice(chosen, size=max_points, replace=False))
        points = embed_2d(predictions.projections[name][chosen], method, seed)
        scatter_map(ax, points, predictions.label[chosen], task, f"{panel_title} (n={len(chosen)})")
    fig.suptitle(f"{title}{METHODS[method][2]} of the {predictions.split} representations")
    return save_figure(fig, path)
