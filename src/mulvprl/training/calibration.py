"""`calibrate_coll=true`: the collision head's temperature, fitted after the final test."""

from __future__ import annotations

import logging
import math
from typing import Any

import torch

from mulvprl.checkpoints import load_trained
from mulvprl.evaluation.calibration import (
    calibrate,
    calibration_metrics,
    refusal,
    write_calibration,
)
from mulvprl.tasks import TESTING, VALIDATION

log = logging.getLogger(__name__)


def calibrate_final(
    ckpt: str,
    datamodule: Any,
    device: torch.device,
    precision: str,
    system: str,
    data: str,
    force: bool = False,
) -> dict[str, Any]:
    """Fit p_coll's temperature on the validation split with the final best checkpoint (the
    weights just tested) and write it beside that checkpoint, unless it makes the validation
    ECE worse and not `force`; metrics.json's calibration/*."""
    trained = load_trained(ckpt)
    result = calibrate(trained.module, datamodule, device, precision, VALIDATION, (TESTING,))
    if result is None:
        log.info("calibrate_coll: %s has no collision head; nothing to calibrate", system)
        return {}
    numbers = calibration_metrics(result)
    refused = None if force else refusal(result, "calibrate_force")
    if refused is not None:
        log.warning("calibrate_coll: %s", refused)
        return {**numbers, "calibration_file": None}
    path = write_calibration(ckpt, result, system=system, data=data)
    log.info(
        "p_coll temperature %.4g (validation ECE %.4f -> %.4f, test %.4f -> %.4f) -> %s",
        result["temperature"],
        numbers["calibration/validation_ece_before"],
        numbers["calibration/validation_ece_after"],
        numbers.get("calibration/testing_ece_before", math.nan),
        numbers.get("calibration/testing_ece_after", math.nan),
        path,
    )
    return {**numbers, "calibration_file": str(path)}
