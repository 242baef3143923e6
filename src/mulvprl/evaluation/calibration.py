"""Temperature scaling of the collision head (Guo et al. 2017): p_coll = sigmoid(logit / T), with
one T > 0 fitted on the validation split's collision frames by minimising their NLL.

Why: the plain Algorithm 2 flies at (1 − p_coll)·V_max, so an over- or under-confident collision
head changes the speed everywhere, although T changes no decision at p ≥ 0.5 (the sign of the
logit stays). The fitted T is written next to the checkpoint (`calibration_path`), where a
flight finds it (`mulvprl-fly calibration=auto`).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import torch
from lightning.pytorch import LightningModule
from torch.nn import functional as F

from mulvprl.datamodules import NavigationDataModule
from mulvprl.errors import MulvprlError
from mulvprl.evaluation.predict import predict_batches
from mulvprl.tasks import COLL, COLL_KEY, TESTING, VALIDATION

ECE_BINS = 15
# T is searched in [1/100, 100]: beyond, the logits are separable (T → 0) or carry nothing (T → ∞)
TEMPERATURE_RANGE = (1e-2, 1e2)
CALIBRATION_SUFFIX = ".calibration.json"


def calibration_path(ckpt: str | Path) -> Path:
    """`<stage>/best.calibration.json` for `<stage>/best.ckpt`: one per checkpoint, beside it."""
    ckpt = Path(ckpt)
    return ckpt.with_name(ckpt.stem + CALIBRATION_SUFFIX)


def file_sha256(path: str | Path) -> str:
    """The checkpoint's identity, so that a calibration of other weights is not applied."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _as_float64(logits: torch.Tensor, labels: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    z = torch.as_tensor(logits, dtype=torch.float64).reshape(-1)
    y = torch.as_tensor(labels, dtype=torch.float64).reshape(-1)
    if z.shape != y.shape or z.numel() == 0:
        raise MulvprlError(
            f"calibration: {z.numel()} logits and {y.numel()} labels: expected as many, at least 1"
        )
    if not bool(torch.isfinite(z).all()):
        raise MulvprlError("calibration: non-finite collision logits")
    return z, y


def nll(logits: torch.Tensor, labels: torch.Tensor, temperature: float = 1.0) -> float:
    """Mean binary cross-entropy of sigmoid(logit / T) against 0/1 labels."""
    z, y = _as_float64(logits, labels)
    return float(F.binary_cross_entropy_with_logits(z / temperature, y))


def ece(probs: torch.Tensor, labels: torch.Tensor, bins: int = ECE_BINS) -> float:
    """Expected calibration error of p_coll as a probability: over `bins` equal-width bins of p,
    the frame-weighted mean |share of collisions − mean p| (the reliability diagram's gap)."""
    p, y = _as_float64(probs, labels)
    index = torch.clamp((p * bins).long(), 0, bins - 1)
    count = torch.bincount(index, minlength=bins).double()
    gap = torch.bincount(index, weights=p, minlength=bins) - torch.bincount(
        index, weights=y, minlength=bins
    )
    return float(gap.abs().sum() / count.sum())


def fit_temperature(
    logits: torch.Tensor,
    labels: torch.Tensor,
    bounds: tuple[float, float] = TEMPERATURE_RANGE,
    iterations: int = 80,
) -> float:
    """The T in `bounds` that minimises the NLL of sigmoid(logit / T).

    The NLL is convex in s = 1/T (a convex function of s·logit), so its derivative
    mean(logit·(sigmoid(s·logit) − y)) increases with s: bisection on its sign (in log s) finds
    the minimum to float precision, vectorised over the frames. At a bound when the minimum lies
    beyond it (separable logits: T → 0; uninformative or inverted ones: T → ∞).
    """
    z, y = _as_float64(logits, labels)
    t_low, t_high = bounds
    if not 0.0 < t_low < t_high:
        raise MulvprlError(f"calibration bounds {bounds}: expected 0 < low < high")

    def slope(log_s: float) -> float:
        return float((z * (torch.sigmoid(math.exp(log_s) * z) - y)).mean())

    low, high = -math.log(t_high), -math.log(t_low)  # log s
    if slope(low) >= 0.0:
        return t_high
    if slope(high) <= 0.0:
        return t_low
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        if slope(middle) < 0.0:
            low = middle
        else:
            high = middle
    return math.exp(-0.5 * (low + high))


def calibration_report(
    logits: torch.Tensor, labels: torch.Tensor, temperature: float
) -> dict[str, float | int]:
    """NLL, ECE and Brier score of the collision frames before (T = 1) and after scaling; the
    accuracy at p ≥ 0.5 is the same for both (T > 0 keeps the sign of each logit)."""
    z, y = _as_float64(logits, labels)
    before, after = torch.sigmoid(z), torch.sigmoid(z / temperature)
    return {
        "frames": int(z.numel()),
        "collisions": int(y.sum()),
        "accuracy": float(((before >= 0.5).double() == y).double().mean()),
        "nll_before": nll(z, y),
        "nll_after": nll(z, y, temperature),
        "ece_before": ece(before, y),
        "ece_after": ece(after, y),
        "brier_before": float(((before - y) ** 2).mean()),
        "brier_after": float(((after - y) ** 2).mean()),
    }


def collision_logits(
    module: LightningModule,
    datamodule: NavigationDataModule,
    split: str = VALIDATION,
    device: str | torch.device = "cpu",
    precision: str | int = "32-true",
) -> tuple[torch.Tensor, torch.Tensor] | None:
    """(logits, 0/1 labels) of the collision head on the collision frames of `split` (the common
    test frames, as evaluation scores them), at the run's precision; None for a system without
    a collision head."""
    logits: list[torch.Tensor] = []
    labels: list[torch.Tensor] = []
    for batch, outputs in predict_batches(module, datamodule, split, device, precision):
        if COLL_KEY not in outputs:
            return None
        mine = batch["task"] == COLL
        logits.append(outputs[COLL_KEY][mine].float().cpu())
        labels.append(batch["label"][mine].float().cpu())
    if not logits or sum(len(x) for x in logits) == 0:
        raise MulvprlError(f"calibration: split {split!r} has no collision frames to fit T on")
    return torch.cat(logits), torch.cat(labels)


def calibrate(
    module: LightningModule,
    datamodule: NavigationDataModule,
    device: str | torch.device = "cpu",
    precision: str | int = "32-true",
    fit_split: str = VALIDATION,
    check_splits: Iterable[str] = (TESTING,),
) -> dict[str, Any] | None:
    """Fit T on `fit_split`'s collision frames; the report on it and on `check_splits` (held
    out: does T carry over?). JSON-ready; None for a system without a collision head."""
    fitted = collision_logits(module, datamodule, fit_split, device, precision)
    if fitted is None:
        return None
    z, y = fitted
    temperature = fit_temperature(z, y)
    result: dict[str, Any] = {
        "temperature": temperature,
        "fitted_on": fit_split,
        "at_bound": temperature in TEMPERATURE_RANGE,
        "ece_bins": ECE_BINS,
        fit_split: calibration_report(z, y, temperature),
    }
    for split in check_splits:
        if split != fit_split:
            try:
                held = collision_logits(module, datamodule, split, device, precision)
            except MulvprlError:  # no collision frames there: nothing to check T on
                result[split] = {"frames": 0}
                continue
            result[split] = calibration_report(*held, temperature)
    return result


def calibration_metrics(result: Mapping[str, Any]) -> dict[str, float]:
    """metrics.json's flat numbers of a `calibrate` result: calibration/temperature and
    calibration/<split>_<nll|ece|brier>_<before|after>."""
    metrics = {"calibration/temperature": float(result["temperature"])}
    for split, report in result.items():
        if isinstance(report, Mapping) and report.get("frames"):
            for key in ("nll", "ece", "brier"):
                for when in ("before", "after"):
                    metrics[f"calibration/{split}_{key}_{when}"] = float(report[f"{key}_{when}"])
    return metrics


def refusal(result: Mapping[str, Any], force_key: str) -> str | None:
    """Why a `calibrate` result is not to be written: its T makes the ECE of the split it was
    fitted on worse (T minimises the NLL, not the ECE, so it can); None when it does not, and
    the one line to say so, naming `force_key` (the config key that writes it anyway)."""
    split = result["fitted_on"]
    before, after = result[split]["ece_before"], result[split]["ece_after"]
    if after <= before:
        return None
    return (
        f"p_coll temperature {result['temperature']:.4g} not written: it makes the {split} ECE "
        f"worse ({before:.4f} -> {after:.4f}); {force_key}=true writes it anyway"
    )


def write_calibration(ckpt: str | Path, result: Mapping[str, Any], **about: Any) -> Path:
    """Write `result` (from `calibrate`) beside `ckpt`, with the checkpoint's name and hash."""
    ckpt = Path(ckpt)
    path = calibration_path(ckpt)
    record = {"ckpt": ckpt.name, "ckpt_sha256": file_sha256(ckpt), **about, **result}
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(record, indent=2) + "\n")
    tmp.replace(path)
    return path


def read_calibration(path: str | Path, ckpt: str | Path | None = None) -> dict[str, Any]:
    """A calibration file; with `ckpt`, checked to be of that checkpoint's weights."""
    path = Path(path)
    try:
        record = json.loads(path.read_text())
        temperature = float(record["temperature"])
    except FileNotFoundError:
        raise MulvprlError(f"calibration={path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise MulvprlError(f"calibration={path}: unreadable ({type(error).__name__})") from None
    if not (math.isfinite(temperature) and temperature > 0.0):
        raise MulvprlError(f"calibration={path}: temperature {temperature}: expected > 0")
    if ckpt is not None and record.get("ckpt_sha256") != file_sha256(ckpt):
        raise MulvprlError(
            f"calibration={path}: fitted for other weights than {ckpt} (calibrate again: "
            "mulvprl-eval ckpt=... calibrate=true, or fly with calibration=none)"
        )
    return record
