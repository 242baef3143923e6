"""mulvprl-fly suite=...: every world of a suite in lockstep, its files and scores, what
mulvprl-compare makes of suite runs (grouped by system over training seeds, never mixing suites
or flight seeds), the paired McNemar test of two of them, the development alias, and the sealed
suite's decision= and ledger line."""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module
from omegaconf import DictConfig
from trained import train_tiny

from mulvprl.apps import compare as compare_app
from mulvprl.apps.fly import run_flight, run_suite
from mulvprl.compare import build_comparison, find_runs
from mulvprl.control.runs import SUITE_METRICS
from mulvprl.errors import MulvprlError
from mulvprl.ledger import HEADLINE, read_ledger
from mulvprl.sim import flight_suite

QUICK = ("camera.width=32", "camera.height=24", "controller.v_max=0.5")
SHORT = ("limits.exploration_time_s=20",)
TINY = ("limits.max_time_s=0.5", "limits.exploration_time_s=0.5")  # a few frames per flight


def fly_config(*overrides: str) -> DictConfig:
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        return compose("fly", overrides=list(overrides), return_hydra_config=False)


def as_run(path: Path) -> Path:
    """What Hydra leaves beside a run's files, so that mulvprl-compare finds it."""
    (path / ".hydra").mkdir(parents=True, exist_ok=True)
    (path / ".hydra" / "config.yaml").write_text("system: null\n")
    return path


@pytest.fixture(scope="module")
def tiny_ckpts(tiny_sim_root: Path, tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    out = tmp_path_factory.mktemp("trained")
    return [train_tiny(tiny_sim_root, out / f"seed{s}", f"seed={s}") for s in (0, 1)]


def test_a_reference_flies_the_suite_and_writes_its_files(tmp_path: Path) -> None:
    cfg = fly_config("policy=expert", "suite=heldout_small", "flight_seeds=[0,1]", *QUICK, *SHORT)
    metrics = run_suite(cfg, tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    worlds = [w["name"] for w in manifest["worlds"]]
    assert worlds == [w.name for w in flight_suite("heldout_small")]
    assert manifest["flight_seeds"] == [0, 1] and manifest["policy"] == "expert"
    assert manifest["controller"]["v_max"] == 0.5 and manifest["camera"] == [32, 24]
    rows = [json.loads(line) for line in (tmp_path / "flights.jsonl").read_text().splitlines()]
    assert [(r["world"], r["seed"]) for r in rows] == [(w, s) for w in worlds for s in (0, 1)]
    assert {r["kind"] for r in rows} == {"route", "rooms", "office", "corridor"}
    assert metrics["system"] == "expert" and metrics["seed"] is None
    assert metrics["training_variant"] == ""  # a reference was trained by nobody
    assert metrics["data"] == f"heldout_small@{manifest['hash'][:8]}/seeds=0,1"
    assert metrics["suite/flights"] == 10 and metrics["suite/success"] == 1.0
    assert metrics["suite/success_lo"] < 1.0 == metrics["suite/success_hi"]
    assert metrics["suite/office/flights"] == 2 and metrics["suite/exploration/flights"] == 4
    assert set(SUITE_METRICS) <= set(metrics)
    scores = json.loads((tmp_path / "scores.json").read_text())
    assert set(scores["world"]) == set(worlds)
    assert (tmp_path / "suite.png").stat().st_size > 0
    # the suite's corridor1 seed 1 is the single flight `world=corridor1 seed=1`
    single = run_flight(fly_config("policy=expert", "world=corridor1", "seed=1", *QUICK), tmp_path)
    (corridor,) = [r for r in rows if r["world"] == "corridor1" and r["seed"] == 1]
    assert single["flight/path_length_m"] == corridor["path_length_m"]
    assert single["flight/outcome"] == corridor["outcome"]


def test_a_trained_policy_flies_the_suite_on_fewer_streams(
    tiny_ckpts: list[Path], tmp_path: Path
) -> None:
    cfg = fly_config(
        f"ckpt={tiny_ckpts[1]}",
        "suite=heldout_small",
        "streams=2",
        "limits.max_time_s=3",
        "limits.exploration_time_s=3",
    )
    metrics = run_suite(cfg, tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert metrics["system"] == "mulvprl" and metrics["seed"] == 1  # the training seed
    assert manifest["ckpt"] == str(tiny_ckpts[1]) and manifest["camera"] == [64, 48]
    assert manifest["training_seed"] == 1 and manifest["streaming"] is True
    assert manifest["calibration"]["applied"] is False  # no calibration file beside it
    assert metrics["suite/flights"] == 5
    rows = (tmp_path / "flights.jsonl").read_text().splitlines()
    assert all(json.loads(r)["steps"] <= 30 for r in rows)


def test_compare_groups_suite_runs_by_system_and_never_mixes_flights(
    tiny_ckpts: list[Path], tmp_path: Path
) -> None:
    limits = ("limits.max_time_s=2", "limits.exploration_time_s=2")
    for i, ckpt in enumerate(tiny_ckpts):
        cfg = fly_config(f"ckpt={ckpt}", "suite=heldout_small", *limits)
        run_suite(cfg, as_run(tmp_path / "mulvprl" / f"train{i}"))
    other = fly_config(f"ckpt={tiny_ckpts[0]}", "suite=heldout_small", "flight_seeds=[3]", *limits)
    run_suite(other, as_run(tmp_path / "mulvprl" / "seeds3"))
    runs, _ = find_runs([tmp_path])
    comparison = build_comparison(runs, [tmp_path], SUITE_METRICS)
    groups = {(g.system, g.data): g for g in comparison.groups}
    assert len(groups) == 2
    (same,) = [g for (_, data), g in groups.items() if data.endswith("seeds=0")]
    assert same.system == "mulvprl" and same.n == 2 and same.seeds == (0, 1)
    assert same.stats["suite/success"].n == 2


def test_compare_prints_mcnemar_for_two_suite_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    expert, straight, seeded = (as_run(tmp_path / name) for name in ("expert", "straight", "s1"))
    run_suite(fly_config("policy=expert", "suite=heldout_small", *QUICK, *SHORT), expert)
    run_suite(fly_config("policy=straight", "suite=heldout_small", *QUICK, *SHORT), straight)
    compare_app.main([str(expert), str(straight), "--metrics", *SUITE_METRICS])
    out = capsys.readouterr().out
    straight_wins = sum(
        json.loads(line)["outcome"] in ("reached_end", "explored")
        for line in (straight / "flights.jsonl").read_text().splitlines()
    )
    assert (
        f"McNemar, 5 paired flights: only expert ({expert}) succeeded on {5 - straight_wins}" in out
    )
    test = compare_app.paired_suite_test(expert, straight)
    assert test.b_only == 0 and 0.0 < test.p_value <= 1.0
    cfg = fly_config("policy=straight", "suite=heldout_small", "flight_seeds=[1]", *QUICK, *SHORT)
    run_suite(cfg, seeded)
    with pytest.raises(MulvprlError, match="different suite flight_seeds"):
        compare_app.paired_suite_test(expert, seeded)


def test_suite_user_errors(tmp_path: Path) -> None:
    with pytest.raises(MulvprlError, match="suite='nowhere'"):
        run_suite(fly_config("policy=expert", "suite=nowhere"), tmp_path)
    with pytest.raises(MulvprlError, match="flight_seeds"):
        run_suite(
            fly_config("policy=expert", "suite=heldout_small", "flight_seeds=[0,0]"), tmp_path
        )
    with pytest.raises(MulvprlError, match="video"):
        run_suite(fly_config("policy=expert", "suite=heldout_small", "video=gif"), tmp_path)
    with pytest.raises(MulvprlError, match="ckpt: required"):
        run_suite(fly_config("suite=heldout_small"), tmp_path)
    assert not (tmp_path / "metrics.json").exists()


def test_development_flies_the_heldout_suite_and_is_recorded_as_it(tmp_path: Path) -> None:
    cfg = fly_config("policy=straight", "suite=development", *QUICK, *TINY)
    metrics = run_suite(cfg, tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["suite"] == metrics["suite/name"] == "heldout"
    assert metrics["data"] == "heldout@92cfa287/seeds=0" and metrics["suite/flights"] == 28
    assert not (tmp_path / "results").exists()  # no ledger line for the development suite


def test_the_sealed_suite_flies_only_for_a_decision(tmp_path: Path) -> None:
    ledger = tmp_path / "results" / "ledger.jsonl"
    run = tmp_path / "run"
    for decision in ((), ("decision=' '",)):
        cfg = fly_config("policy=straight", "suite=sealed", *decision, f"ledger={ledger}")
        with pytest.raises(MulvprlError, match=r"^decision: required with suite=sealed"):
            run_suite(cfg, run)
    for cfg, fly in (
        (fly_config("policy=straight", "suite=heldout_small", "decision=x"), run_suite),
        (fly_config("policy=straight", "world=corridor1", "decision=x"), run_flight),
    ):
        with pytest.raises(MulvprlError, match=r"^decision: only with suite=sealed"):
            fly(cfg, run)
    assert not ledger.exists() and not run.exists()  # refused before anything was flown
    assert fly_config().ledger == str(Path(fly_config().paths.root_dir) / "results/ledger.jsonl")


def test_the_command_line_refuses_the_sealed_suite_without_a_decision(tmp_path: Path) -> None:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MULVPRL_ROOT": str(tmp_path)}
    command = [sys.executable, "-m", "mulvprl.apps.fly", "policy=straight", "suite=sealed"]
    result = subprocess.run(
        command, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300
    )
    assert result.returncode == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: decision: required with suite=sealed"), last
    assert not (tmp_path / "results").exists() and not list(tmp_path.rglob("metrics.json"))


def test_each_flight_of_the_sealed_suite_is_a_line_of_the_ledger(
    tiny_ckpts: list[Path], tmp_path: Path
) -> None:
    ledger = tmp_path / "results" / "ledger.jsonl"  # never the committed one
    decision = "decision='test: the ledger line'"
    cfg = fly_config("policy=straight", "suite=sealed", decision, f"ledger={ledger}", *QUICK, *TINY)
    metrics = run_suite(cfg, tmp_path / "straight")
    manifest = json.loads((tmp_path / "straight" / "manifest.json").read_text())
    (line,) = read_ledger(ledger)
    assert line["decision"] == manifest["decision"] == "test: the ledger line"
    assert line["suite"] == manifest["suite"] == "sealed"
    assert line["suite_hash"] == manifest["hash"] == metrics["suite/hash"]
    assert line["flight_seeds"] == [0] and metrics["suite/flights"] == 60
    assert line["scores"] == {key: metrics[key] for key in HEADLINE}
    assert line["policy"] == line["system"] == "straight" and line["training_seed"] is None
    assert line["ckpt"] is line["ckpt_sha256"] is line["coll_ckpt_sha256"] is None
    assert re.fullmatch(r"[0-9a-f]{40}|unknown", line["commit"]) and line["dirty"] in (
        True,
        False,
        None,
    )
    assert datetime.strptime(line["date"], "%Y-%m-%dT%H:%M:%SZ")
    assert line["cpu"] and line["threads"] == 1 and line["run_dir"] == str(tmp_path / "straight")
    assert line["limits"]["max_time_s"] == 0.5 and line["camera"] == [32, 24]
    assert line["controller"]["v_max"] == 0.5 and line["noise"] is True
    # a checkpoint's flight: its sha256, appended below the first line
    cfg = fly_config(f"ckpt={tiny_ckpts[0]}", "suite=sealed", decision, f"ledger={ledger}", *TINY)
    run_suite(cfg, tmp_path / "model")
    first, second = read_ledger(ledger)
    assert first == line
    assert second["ckpt_sha256"] == hashlib.sha256(tiny_ckpts[0].read_bytes()).hexdigest()
    assert second["system"] == "mulvprl" and second["training_seed"] == 0
    assert second["ckpt"] == str(tiny_ckpts[0]) and second["coll_ckpt_sha256"] is None
