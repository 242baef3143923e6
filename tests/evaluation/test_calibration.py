"""Temperature scaling of p_coll: the fit, ECE, and the file that training and mulvprl-eval write
beside a checkpoint (unless it makes the ECE worse) and mulvprl-fly reads when asked
(calibration=auto; its default flies the head as trained)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from eval_runs import compose_app, train_tiny

from mulvprl.apps import eval as eval_app
from mulvprl.apps.fly import run_flight, run_suite
from mulvprl.checkpoints import load_policy
from mulvprl.errors import MulvprlError
from mulvprl.evaluation.calibration import (
    TEMPERATURE_RANGE,
    calibration_path,
    calibration_report,
    ece,
    fit_temperature,
    nll,
    read_calibration,
)


def overconfident(temperature: float, n: int = 50_000, seed: int = 0):
    """Labels drawn from sigmoid(z), logits z·T: a head whose true temperature is T."""
    generator = torch.Generator().manual_seed(seed)
    z = 3.0 * torch.randn(n, generator=generator, dtype=torch.float64)
    y = (torch.rand(n, generator=generator, dtype=torch.float64) < torch.sigmoid(z)).double()
    return z * temperature, y


@pytest.mark.parametrize("true_t", [0.5, 1.0, 2.5])
def test_the_fit_recovers_a_known_temperature(true_t: float) -> None:
    logits, labels = overconfident(true_t)
    fitted = fit_temperature(logits, labels)
    assert fitted == pytest.approx(true_t, rel=0.03)
    # the minimum of the NLL, to float precision
    best = nll(logits, labels, fitted)
    assert best <= nll(logits, labels, fitted * 1.001)
    assert best <= nll(logits, labels, fitted / 1.001)
    grid = np.geomspace(0.2, 5.0, 400)
    assert best <= min(nll(logits, labels, t) for t in grid) + 1e-12


def test_scaling_lowers_nll_and_ece_of_an_overconfident_head_and_keeps_its_decisions() -> None:
    logits, labels = overconfident(2.5, seed=1)
    report = calibration_report(logits, labels, fit_temperature(logits, labels))
    assert report["frames"] == 50_000 and 0 < report["collisions"] < 50_000
    assert report["nll_after"] < report["nll_before"]
    assert report["ece_after"] < 0.01 < 0.05 < report["ece_before"]
    assert report["brier_after"] < report["brier_before"]
    scaled = torch.sigmoid(logits / 2.5) >= 0.5
    assert torch.equal(scaled, torch.sigmoid(logits) >= 0.5)  # T > 0 changes no p >= 0.5 call


def test_ece_by_hand() -> None:
    probs = torch.tensor([0.1, 0.1, 0.9, 0.9, 1.0])
    labels = torch.tensor([0.0, 1.0, 1.0, 1.0, 1.0])
    # bin [0.0, 0.1) is empty; 0.1 falls in bin 1: |0.1 - 0.5|·2; bin 9 holds 0.9, 0.9, 1.0
    expected = (abs(0.1 - 0.5) * 2 + abs((0.9 + 0.9 + 1.0) / 3 - 1.0) * 3) / 5
    assert ece(probs, labels, bins=10) == pytest.approx(expected)
    assert ece(torch.tensor([0.3, 0.3, 0.3]), torch.tensor([0.0, 1.0, 0.0])) == pytest.approx(
        abs(0.3 - 1 / 3)
    )


def test_separable_or_uninformative_logits_end_at_a_bound() -> None:
    labels = torch.tensor([0.0, 0.0, 1.0, 1.0])
    assert fit_temperature(torch.tensor([-2.0, -1.0, 1.0, 2.0]), labels) == TEMPERATURE_RANGE[0]
    assert fit_temperature(torch.tensor([2.0, 1.0, -1.0, -2.0]), labels) == TEMPERATURE_RANGE[1]
    with pytest.raises(MulvprlError, match="logits"):
        fit_temperature(torch.tensor([1.0]), torch.tensor([1.0, 0.0]))


@pytest.fixture(scope="module")
def calibrated_run(tiny_sim_root: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    return train_tiny(tiny_sim_root, tmp_path_factory.mktemp("calibrated"), "calibrate_coll=true")


def test_training_writes_the_calibration_beside_the_best_checkpoint(calibrated_run) -> None:
    ckpt = Path(calibrated_run["ckpt"])
    path = calibration_path(ckpt)
    assert path == ckpt.parent / "best.calibration.json" and path.is_file()
    record = read_calibration(path, ckpt)  # of these weights
    assert record["fitted_on"] == "validation" and record["ckpt"] == "best.ckpt"
    assert record["system"] == "mulvprl" and record["ece_bins"] == 15
    assert TEMPERATURE_RANGE[0] <= record["temperature"] <= TEMPERATURE_RANGE[1]
    for split in ("validation", "testing"):
        report = record[split]
        assert report["frames"] > 0
        assert {"ece_before", "ece_after", "nll_before", "nll_after"} <= set(report)
    # T minimises the validation NLL, so it never raises it
    assert record["validation"]["nll_after"] <= record["validation"]["nll_before"] + 1e-12
    metrics = calibrated_run["metrics"]
    assert metrics["calibration/temperature"] == record["temperature"]
    assert metrics["calibration/testing_ece_after"] == record["testing"]["ece_after"]
    assert metrics["calibration_file"] == str(path)


def test_flights_read_the_calibration_file(calibrated_run, tmp_path: Path) -> None:
    ckpt = calibrated_run["ckpt"]
    t = read_calibration(calibration_path(ckpt))["temperature"]
    base = [f"ckpt={ckpt}", "world=office", "limits.max_time_s=1", "noise=false"]
    flights = {}
    for mode in ("auto", "none"):
        run_flight(compose_app("fly", *base, f"calibration={mode}"), tmp_path / mode)
        flights[mode] = json.loads((tmp_path / mode / "flight.json").read_text())
    auto, none = flights["auto"]["calibration"], flights["none"]["calibration"]
    assert auto == {
        "mode": "auto",
        "file": str(calibration_path(ckpt)),
        "temperature": t,
        "applied": True,
    }
    assert none["applied"] is False and none["temperature"] == 1.0
    # the policy that flew: p_coll = sigmoid(logit / T) of the raw collision logit
    calibrated = load_policy(ckpt, calibration="auto").policy
    assert calibrated.coll_temperature == t
    width, height = calibrated.image_size[1], calibrated.image_size[0]
    frame = np.full((height, width), 90, dtype=np.uint8)
    logit = calibrated.outputs([frame])["coll"][0]
    calibrated.reset()
    assert calibrated(frame).coll_prob == pytest.approx(float(torch.sigmoid(logit / t)), rel=1e-6)


def test_suite_flights_read_the_calibration_file(calibrated_run, tmp_path: Path) -> None:
    ckpt = calibrated_run["ckpt"]
    limits = ("limits.max_time_s=1", "limits.exploration_time_s=1")
    cfg = compose_app("fly", f"ckpt={ckpt}", "suite=heldout_small", "calibration=auto", *limits)
    metrics = run_suite(cfg, tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    t = read_calibration(calibration_path(ckpt))["temperature"]
    assert manifest["calibration"]["applied"] is True
    assert manifest["calibration"]["temperature"] == t
    assert metrics["suite/coll_temperature"] == t and metrics["calibration"] == "auto"
    assert json.loads((tmp_path / "metrics.json").read_text()) == metrics


def fly_dir(*overrides: str) -> str:
    """The run directory mulvprl-fly gives these overrides."""
    from hydra import compose, initialize_config_module
    from hydra.core.hydra_config import HydraConfig

    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose("fly", overrides=list(overrides), return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    return str(cfg.hydra.run.dir)


def test_a_calibration_file_does_not_change_a_default_flight(
    calibrated_run, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    # Issue 24: a calibration file beside the checkpoint silently changed the default flight.
    ckpt = calibrated_run["ckpt"]
    assert calibration_path(ckpt).is_file()
    base = [f"ckpt={ckpt}", "world=office", "limits.max_time_s=1", "noise=false"]
    flights, metrics = {}, {}
    with caplog.at_level("INFO", logger="mulvprl.checkpoints"):
        for name, extra in (("default", []), ("none", ["calibration=none"])):
            metrics[name] = run_flight(compose_app("fly", *base, *extra), tmp_path / name)
            flights[name] = json.loads((tmp_path / name / "flight.json").read_text())
    assert flights["default"]["calibration"]["mode"] == "none"
    assert flights["default"]["per_step"] == flights["none"]["per_step"]
    assert metrics["default"]["flight/coll_temperature"] == 1.0
    assert metrics["default"]["calibration"] == "none"
    assert metrics["default"]["calibration_file"] is None
    assert "p_coll as trained, T = 1 (calibration=none)" in caplog.messages


def test_a_calibrated_flight_has_its_own_run_folder_and_records_its_temperature(
    calibrated_run, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    from mulvprl.compare import build_comparison, find_runs

    ckpt = calibrated_run["ckpt"]
    base = [f"ckpt={ckpt}", "world=office", "limits.max_time_s=1", "noise=false"]
    assert fly_dir(*base, "calibration=auto") != fly_dir(*base)
    assert "calibration=auto" in Path(fly_dir(*base, "calibration=auto")).name
    t = read_calibration(calibration_path(ckpt))["temperature"]
    with caplog.at_level("INFO", logger="mulvprl.checkpoints"):
        metrics = run_flight(compose_app("fly", *base, "calibration=auto"), tmp_path / "auto")
    assert metrics["flight/coll_temperature"] == t and metrics["calibration"] == "auto"
    assert metrics["calibration_file"] == str(calibration_path(ckpt))
    assert json.loads((tmp_path / "auto" / "metrics.json").read_text()) == metrics
    assert [m for m in caplog.messages if m.startswith("p_coll")] == [
        f"p_coll = sigmoid(logit / T), T = {t:.4g} from {calibration_path(ckpt)}"
    ]
    # mulvprl-compare keeps it apart from the uncalibrated flight and reads its temperature
    run_flight(compose_app("fly", *base), tmp_path / "default")
    for name, overrides in (("auto", ["calibration=auto"]), ("default", [])):
        (tmp_path / name / ".hydra").mkdir()
        (tmp_path / name / ".hydra" / "config.yaml").write_text("system: null\n")
        (tmp_path / name / ".hydra" / "overrides.yaml").write_text(json.dumps(overrides))
    runs, _ = find_runs([tmp_path])
    comparison = build_comparison(runs, [tmp_path], ("flight/coll_temperature",))
    temperatures = {g.variant: g.stats["flight/coll_temperature"].mean for g in comparison.groups}
    assert sorted(temperatures.values()) == sorted([1.0, t]) and len(temperatures) == 2


def refused_calibration(monkeypatch: pytest.MonkeyPatch) -> None:
    """T = 50 flattens p_coll towards 0.5: the validation ECE gets worse."""
    import mulvprl.evaluation.calibration as calibration

    monkeypatch.setattr(calibration, "fit_temperature", lambda *args, **kwargs: 50.0)


def test_eval_refuses_a_calibration_that_makes_the_ece_worse_unless_forced(
    calibrated_run, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog
) -> None:
    ckpt = tmp_path / "head" / "best.ckpt"
    ckpt.parent.mkdir()
    shutil.copy(calibrated_run["ckpt"], ckpt)
    refused_calibration(monkeypatch)
    base = [f"ckpt={ckpt}", f"out_dir={tmp_path / 'eval'}", "device=cpu", "pictures=false"]
    with caplog.at_level("WARNING"):
        metrics = eval_app.run_eval(compose_app("eval", *base, "calibrate=true"))
    before = metrics["calibration/validation_ece_before"]
    after = metrics["calibration/validation_ece_after"]
    assert after > before
    assert not calibration_path(ckpt).exists() and metrics["calibration_file"] is None
    (line,) = [m for m in caplog.messages if "not written" in m]
    assert f"({before:.4f} -> {after:.4f})" in line and "calibrate_force=true" in line
    forced = compose_app("eval", *base, "calibrate=true", "calibrate_force=true")
    metrics = eval_app.run_eval(forced)
    assert read_calibration(calibration_path(ckpt), ckpt)["temperature"] == 50.0
    assert metrics["calibration_file"] == str(calibration_path(ckpt))


def test_training_refuses_a_calibration_that_makes_the_ece_worse_unless_forced(
    tiny_sim_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    refused_calibration(monkeypatch)
    refused = train_tiny(tiny_sim_root, tmp_path / "refused", "calibrate_coll=true")
    assert not calibration_path(refused["ckpt"]).exists()
    assert refused["metrics"]["calibration_file"] is None
    assert refused["metrics"]["calibration/temperature"] == 50.0
    forced = train_tiny(
        tiny_sim_root, tmp_path / "forced", "calibrate_coll=true", "calibrate_force=true"
    )
    assert read_calibration(calibration_path(forced["ckpt"]))["temperature"] == 50.0


def test_a_calibration_of_other_weights_is_not_applied(calibrated_run, tmp_path: Path) -> None:
    ckpt = tmp_path / "head" / "best.ckpt"
    ckpt.parent.mkdir()
    shutil.copy(calibrated_run["ckpt"], ckpt)
    record = json.loads(calibration_path(calibrated_run["ckpt"]).read_text())
    stale = {**record, "ckpt_sha256": "0" * 64}
    calibration_path(ckpt).write_text(json.dumps(stale))
    loaded = load_policy(ckpt, calibration="auto")
    assert loaded.calibration["applied"] is False and "other weights" in loaded.calibration["note"]
    assert loaded.policy.coll_temperature == 1.0
    with pytest.raises(MulvprlError, match="other weights"):
        load_policy(ckpt, calibration=str(calibration_path(ckpt)))
    with pytest.raises(MulvprlError, match="no such file"):
        load_policy(ckpt, calibration=str(tmp_path / "missing.json"))
    assert load_policy(ckpt, calibration="auto").calibration["applied"] is False
    calibration_path(ckpt).unlink()
    assert load_policy(ckpt, calibration="auto").calibration["note"] == "no calibration file"


def test_eval_calibrates_an_existing_checkpoint(calibrated_run, tmp_path: Path) -> None:
    ckpt = tmp_path / "head" / "best.ckpt"
    ckpt.parent.mkdir()
    shutil.copy(calibrated_run["ckpt"], ckpt)
    out = f"out_dir={tmp_path / 'eval'}"
    cfg = compose_app("eval", f"ckpt={ckpt}", out, "device=cpu", "pictures=false", "calibrate=true")
    metrics = eval_app.run_eval(cfg)
    record = read_calibration(calibration_path(ckpt), ckpt)
    # the same weights and validation frames as the training's own calibration
    trained_t = calibrated_run["metrics"]["calibration/temperature"]
    assert record["temperature"] == pytest.approx(trained_t)
    assert metrics["calibration/validation_ece_after"] == record["validation"]["ece_after"]
    trained_record = read_calibration(calibration_path(calibrated_run["ckpt"]))
    for split in ("validation", "testing"):
        assert record[split]["nll_before"] == pytest.approx(trained_record[split]["nll_before"])
    loaded = load_policy(ckpt, calibration="auto")
    assert loaded.policy.coll_temperature == record["temperature"]
