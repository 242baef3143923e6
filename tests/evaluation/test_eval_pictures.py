"""Pictures and representation maps on synthetic predictions with a known structure."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from eval_synthetic import synthetic_predictions
from matplotlib.image import imread

from mulvprl.evaluation import (
    MissingExtraError,
    collision_confusion,
    confusion_picture,
    embed_2d,
    metrics_record,
    representation_map,
    steering_curves,
    steering_histogram,
)
from mulvprl.evaluation.predict import Evaluation
from mulvprl.tasks import COLL, STEER


def picture(path: Path) -> np.ndarray:
    """The PNG as an (H, W, C) array, after checking it is a real, non-blank PNG."""
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = imread(path)
    assert image.std() > 0.05  # something is drawn
    return image


def test_pictures_are_pngs_of_sensible_size(tmp_path: Path) -> None:
    predictions = synthetic_predictions()
    curves = picture(steering_curves(predictions, tmp_path / "curves.png", title="x: "))
    histogram = picture(steering_histogram(predictions, tmp_path / "hist.png"))
    confusion = picture(confusion_picture(np.array([[5, 2], [1, 7]]), tmp_path / "cm.png"))
    for image in (curves, histogram, confusion):
        assert 300 <= image.shape[0] <= 2000 and 300 <= image.shape[1] <= 2000
    # Three steering trajectories: one row of three panels, wider than high.
    assert curves.shape[1] > 2 * curves.shape[0]


def test_curves_panel_count_follows_max_trajectories(tmp_path: Path) -> None:
    predictions = synthetic_predictions()
    one = picture(steering_curves(predictions, tmp_path / "one.png", max_trajectories=1))
    three = picture(steering_curves(predictions, tmp_path / "three.png", max_trajectories=3))
    assert one.shape[1] < three.shape[1]


def test_tsne_map_keeps_neighbours_with_similar_labels(tmp_path: Path) -> None:
    predictions = synthetic_predictions()
    steer = predictions.task == STEER
    points = embed_2d(predictions.projections["steer"][steer], "tsne")
    labels = predictions.label[steer]
    distances = np.linalg.norm(points[:, None] - points[None], axis=-1)
    np.fill_diagonal(distances, np.inf)
    neighbour_gap = np.abs(labels - labels[distances.argmin(axis=1)]).mean()
    random_gap = np.abs(labels[:, None] - labels[None]).mean()
    assert neighbour_gap < 0.2 * random_gap
    image = picture(representation_map(predictions, tmp_path / "tsne.png", "tsne"))
    assert image.shape[1] > image.shape[0]  # two panels side by side


@pytest.mark.slow
def test_umap_map_is_drawn(tmp_path: Path) -> None:
    # umap-learn compiles with numba on first use (tens of seconds): slow.
    picture(representation_map(synthetic_predictions(), tmp_path / "umap.png", "umap"))


def test_missing_extra_is_one_clear_line(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "sklearn", None)
    with pytest.raises(MissingExtraError) as info:
        representation_map(synthetic_predictions(), tmp_path / "tsne.png", "tsne")
    message = str(info.value)
    assert "\n" not in message
    assert "scikit-learn" in message and "pip install 'mulvprl[viz]'" in message
    assert not (tmp_path / "tsne.png").exists()


def test_metrics_record_names_metrics_as_the_training_app(tmp_path: Path) -> None:
    evaluation = Evaluation(
        predictions=synthetic_predictions(),
        metrics={"steer_rmse": 0.1, "steer_acc_0.05": 0.5, "coll_acc": 0.75, "loss": 0.3},
        confusion=np.array([[3, 1], [0, 4]]),
        references={"steer_mean": 0.0, "coll_majority": 1},
    )
    record = metrics_record(evaluation, (0.05, 0.1))
    assert record["test/steer_rmse"] == 0.1 and record["test/loss"] == 0.3
    assert record["steer_acc_epsilon"] == {"0.05": 0.5}
    assert record["coll_confusion"]["matrix"] == [[3, 1], [0, 4]]
    assert record["coll_confusion"]["fp"] == 1
    assert record["samples"] == {"steer": 60, "coll": 20}
    assert (record["test/frames_steer"], record["test/frames_coll"]) == (60, 20)
    assert len(record["test/frames_hash"]) == 40


def test_confusion_counts_p_of_exactly_one_half_as_a_collision() -> None:
    predictions = synthetic_predictions()
    coll = predictions.task == COLL
    collisions = int(predictions.label[coll].sum())
    predictions.coll_prob[coll] = 0.5
    assert collision_confusion(predictions).tolist() == [[0, 20 - collisions], [0, collisions]]
    predictions.coll_prob[coll] = np.nextafter(np.float32(0.5), np.float32(0))
    assert collision_confusion(predictions).tolist() == [[20 - collisions, 0], [collisions, 0]]
    predictions.coll_prob[:] = np.nan  # no collision head
    assert collision_confusion(predictions) is None
