"""Evaluation of trained systems: predictions over a split, metrics, pictures, embedding maps."""

from mulvprl.evaluation.embeddings import MissingExtraError, embed_2d, representation_map
from mulvprl.evaluation.pictures import confusion_picture, steering_curves, steering_histogram
from mulvprl.evaluation.predict import (
    DEFAULT_EPSILONS,
    EVAL_SPLITS,
    Evaluation,
    SplitPredictions,
    collision_confusion,
    evaluate,
    precision_plugin,
    predict_batches,
)
from mulvprl.evaluation.records import (
    metrics_record,
    write_free_views_csv,
    write_predictions_csv,
)

__all__ = [
    "DEFAULT_EPSILONS",
    "EVAL_SPLITS",
    "Evaluation",
    "MissingExtraError",
    "SplitPredictions",
    "collision_confusion",
    "confusion_picture",
    "embed_2d",
    "evaluate",
    "metrics_record",
    "precision_plugin",
    "predict_batches",
    "representation_map",
    "steering_curves",
    "steering_histogram",
    "write_free_views_csv",
    "write_predictions_csv",
]
