"""mulvprl-fly: references and a trained policy fly, write their files; compare reads them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_module
from omegaconf import DictConfig
from trained import train_tiny

from mulvprl.apps.fly import run_flight
from mulvprl.checkpoints import load_policy
from mulvprl.compare import build_comparison, find_runs
from mulvprl.control import Window
from mulvprl.control.runs import TABLE_METRICS
from mulvprl.errors import MulvprlError
from mulvprl.resolvers import fly_label


def fly_config(*overrides: str) -> DictConfig:
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        return compose("fly", overrides=list(overrides), return_hydra_config=False)


@pytest.fixture(scope="module")
def tiny_ckpt(tiny_sim_root: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return train_tiny(tiny_sim_root, tmp_path_factory.mktemp("trained"))


def test_trained_policy_flies_and_writes_its_files(tiny_ckpt: Path, tmp_path: Path) -> None:
    cfg = fly_config(f"ckpt={tiny_ckpt}", "world=office", "limits.max_time_s=3", "video=gif")
    metrics = run_flight(cfg, tmp_path)
    flight = json.loads((tmp_path / "flight.json").read_text())
    assert flight["system"] == metrics["system"] == "mulvprl"
    assert flight["camera"] == [64, 48] and flight["streaming"] is True
    # trained at data.history=3, step=2 of the 10 Hz recording: frames 0.2 s apart, as the script
    assert flight["window"] == {
        "history": 3,
        "step": 2,
        "frames": 4,
        "frame_period_s": 0.1,
        "frames_apart_s": 0.2,
        "span_s": 0.6,
    }
    assert flight["coll_window"] is None
    controller = flight["controller"]
    assert controller["stop_threshold"] is None and controller["dt_s"] == 0.1
    assert controller["alpha"] == 0.2 and controller["alpha_step"] == pytest.approx(0.1055728)
    # calibration=none (the default): the head as trained
    assert flight["calibration"]["applied"] is False
    assert flight["calibration"]["temperature"] == 1.0
    assert flight["outcome"] in ("timeout", "collision", "trapped")
    assert len(flight["per_step"]["coll_prob"]) == flight["steps"] <= 30
    assert all(0.0 <= p <= 1.0 for p in flight["per_step"]["coll_prob"])
    assert metrics["data"] == "office"
    assert (
        sum(metrics[f"flight/{o}"] for o in ("reached_end", "collision", "trapped", "timeout")) == 1
    )
    for name in ("flight.png", "camera.gif", "metrics.json"):
        assert (tmp_path / name).stat().st_size > 0


def test_references_fly_at_the_simulator_data_configs_size(tmp_path: Path) -> None:
    cfg = fly_config("policy=straight", "limits.max_time_s=0.3")
    assert (cfg.reference_data.width, cfg.reference_data.height) == (128, 96)  # conf/data/sim
    small = fly_config("policy=straight", "limits.max_time_s=0.3", "reference_data.width=32")
    run_flight(small, tmp_path)
    flight = json.loads((tmp_path / "flight.json").read_text())
    assert flight["camera"] == [32, 96] and flight["window"] is None


def test_reference_flights_are_read_by_compare(tmp_path: Path) -> None:
    for seed in (0, 1):
        cfg = fly_config(
            "policy=straight",
            "world=corridor1",
            f"seed={seed}",
            "camera.width=16",
            "camera.height=12",
            "controller.v_max=0.5",
        )
        cfg_dir = tmp_path / "straight" / "corridor1" / f"seed={seed}"
        run_flight(cfg, cfg_dir)
        (cfg_dir / ".hydra").mkdir()
        (cfg_dir / ".hydra" / "config.yaml").write_text("system: null\n")
    runs, _ = find_runs([tmp_path])
    comparison = build_comparison(runs, [tmp_path], TABLE_METRICS)
    (group,) = comparison.groups
    assert (group.system, group.data, group.n) == ("straight", "corridor1", 2)
    assert group.stats["flight/collision"].mean == 1.0
    assert 15.0 < group.stats["flight/path_length_m"].mean < 30.0


def test_labels_and_user_errors(tiny_ckpt: Path, tmp_path: Path) -> None:
    assert fly_label("expert", None) == "expert"
    label = fly_label("model", str(tiny_ckpt))
    assert label.startswith("trained") or "head" in label
    assert label != fly_label("model", str(tiny_ckpt), str(tiny_ckpt))
    with pytest.raises(MulvprlError, match="ckpt: required"):
        run_flight(fly_config(), tmp_path)
    with pytest.raises(MulvprlError, match="policy=hover"):
        run_flight(fly_config("policy=hover"), tmp_path)


def test_video_app_streams_footage(tiny_ckpt: Path, tiny_sim_root: Path, tmp_path: Path) -> None:
    from mulvprl.apps.video import main

    images = tiny_sim_root / "testing" / "steer001" / "images"
    main([str(tiny_ckpt), str(images), "--out", str(tmp_path)])
    rows = (tmp_path / "predictions.csv").read_text().splitlines()
    assert len(rows) == 1 + len(list(images.iterdir()))
    assert all(0.0 <= float(r.split(",")[3]) <= 1.0 for r in rows[1:])
    assert (tmp_path / "annotated.mp4").stat().st_size > 0


def test_video_app_writes_under_outputs_not_beside_the_footage(
    tiny_ckpt: Path, tiny_sim_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mulvprl.apps.video import main

    footage = tmp_path / "dataset" / "images"
    footage.mkdir(parents=True)
    for path in sorted((tiny_sim_root / "testing" / "steer001" / "images").iterdir())[:5]:
        (footage / path.name).write_bytes(path.read_bytes())
    monkeypatch.setenv("MULVPRL_ROOT", str(tmp_path / "root"))
    main([str(tiny_ckpt), str(footage)])
    assert [p.name for p in footage.parent.iterdir()] == ["images"]
    (out,) = (tmp_path / "root" / "outputs" / "videos").glob("*/dataset_images-*")
    assert out.parent.name == fly_label("model", str(tiny_ckpt))
    assert len((out / "predictions.csv").read_text().splitlines()) == 1 + 5


def test_a_collision_only_system_flies_only_as_the_collision_policy(
    tiny_ckpt: Path, tiny_sim_root: Path, tmp_path: Path
) -> None:
    coll_only = train_tiny(tiny_sim_root, tmp_path, "experiment=mulvprl_no_reg_mlp")
    with pytest.raises(MulvprlError, match="no steering head"):
        load_policy(str(coll_only))
    loaded = load_policy(str(tiny_ckpt), coll_ckpt=str(coll_only))
    width, height = loaded.frame_size
    prediction = loaded.policy(np.full((height, width), 128, dtype=np.uint8))
    assert 0.0 <= prediction.coll_prob <= 1.0
    assert loaded.system == "mulvprl+mulvprl_no_reg_mlp_coll"
    assert loaded.window == loaded.coll_window == Window(history=3, step=2)
