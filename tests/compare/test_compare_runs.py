"""Discovery of runs under run and sweep directories, and how far unfinished runs got."""

from __future__ import annotations

from pathlib import Path

import pytest
from fake_runs import fake_metrics, write_run

from mulvprl.compare import find_run_dirs, find_runs, load_run
from mulvprl.compare.runs import TRAINING_VARIANT, training_variant
from mulvprl.errors import MulvprlError


def test_nested_runs_are_found_at_any_depth(tmp_path: Path) -> None:
    deep = write_run(tmp_path / "a" / "b" / "c" / "run", metrics=fake_metrics("mulvprl", "sim", 0))
    shallow = write_run(tmp_path / "top", seed=1, metrics=fake_metrics("mulvprl", "sim", 1))
    # A .hydra folder below a run (e.g. a nested tool's output) is not another run.
    (deep / "head" / "inner" / ".hydra").mkdir(parents=True)
    (deep / "head" / "inner" / ".hydra" / "config.yaml").write_text("system: x\n")
    assert find_run_dirs(tmp_path) == sorted([deep, shallow])
    assert find_run_dirs(deep) == [deep]


def test_the_same_run_under_two_given_dirs_counts_once(tmp_path: Path) -> None:
    run = write_run(tmp_path / "sweep" / "run", metrics=fake_metrics("mulvprl", "sim", 0))
    runs, _ = find_runs([tmp_path / "sweep", run])
    assert [r.path for r in runs] == [run]


def test_hydra_folders_of_other_apps_are_skipped_not_failed(tmp_path: Path) -> None:
    write_run(tmp_path / "run", metrics=fake_metrics("mulvprl", "sim", 0))
    (tmp_path / "sim_recording" / ".hydra").mkdir(parents=True)
    (tmp_path / "sim_recording" / ".hydra" / "config.yaml").write_text("scale: tiny\n")
    runs, skipped = find_runs([tmp_path])
    assert [r.path.name for r in runs] == ["run"]
    assert skipped == [tmp_path / "sim_recording"]


def test_unfinished_run_reports_stage_progress(tmp_path: Path) -> None:
    path = write_run(tmp_path / "run", seed=3, done=("contrastive",), started=("head",))
    run = load_run(path)
    assert run.status == "unfinished" and run.metrics is None
    assert (run.system, run.data, run.seed) == ("mulvprl", "sim", 3)
    assert [(s.name, s.done, s.has_checkpoint) for s in run.stages] == [
        ("contrastive", True, True),
        ("head", False, True),
    ]
    problem = run.describe_problem()
    assert "no metrics.json" in problem
    assert "contrastive done" in problem and "head started (last.ckpt, no done.json)" in problem


def test_unfinished_run_is_named_after_its_experiment_file(tmp_path: Path) -> None:
    """The saved config keeps `system` as the interpolation train.yaml derives it with."""
    derived = "${system_name:${hydra:runtime.choices.experiment}}"
    path = write_run(tmp_path / "run", system=derived, done=("contrastive",))
    hydra_file = path / ".hydra" / "hydra.yaml"
    choices = "  runtime:\n    choices:\n      experiment: mine/ablation\n"
    hydra_file.write_text(hydra_file.read_text() + choices)
    assert load_run(path).system == "mine-ablation"


def test_run_that_never_started_a_stage(tmp_path: Path) -> None:
    run = load_run(write_run(tmp_path / "run", done=()))
    assert "contrastive not started, head not started" in run.describe_problem()


def test_corrupt_metrics_are_reported_with_the_parse_error(tmp_path: Path) -> None:
    run = load_run(write_run(tmp_path / "run", metrics='{"test/steer_rmse": 0.1,'))
    assert run.status == "corrupt" and run.metrics is None
    assert "corrupt metrics.json" in run.error and "line 1" in run.error
    not_object = load_run(write_run(tmp_path / "run2", metrics="[1, 2]"))
    assert "expected a JSON object, got list" in not_object.error


def test_unreadable_config_is_a_corrupt_run(tmp_path: Path) -> None:
    (tmp_path / "run" / ".hydra").mkdir(parents=True)
    (tmp_path / "run" / ".hydra" / "config.yaml").write_text("system: [unclosed\n")
    run = load_run(tmp_path / "run")
    assert run.status == "corrupt" and "unreadable .hydra/config.yaml" in run.error


def test_variant_keeps_only_result_changing_overrides(tmp_path: Path) -> None:
    plain = load_run(
        write_run(tmp_path / "a", overrides=("resume=false", "trainer.accelerator=cpu"))
    )
    assert plain.variant == ""
    swept = load_run(
        write_run(tmp_path / "b", overrides=("hp.head.lr=0.01", "+trainer.max_epochs=3"))
    )
    assert swept.variant == "+trainer.max_epochs=3,hp.head.lr=0.01"


def test_flights_of_differently_trained_models_are_different_variants(tmp_path: Path) -> None:
    """A flight's metrics carry its checkpoint's training variant, found from the checkpoint's
    path (a DAgger round's checkpoint sits one folder deeper): a lever's models are not averaged
    with the default's as if they were seeds."""
    lever = write_run(tmp_path / "train-lever", overrides=("data.simulate.free_view_share=0.3",))
    plain = write_run(tmp_path / "train-plain")
    assert training_variant(lever / "round1" / "head" / "best.ckpt") == (
        "data.simulate.free_view_share=0.3"
    )
    assert training_variant(plain / "head" / "best.ckpt") == ""
    assert training_variant(tmp_path / "elsewhere" / "best.ckpt") == ""
    for name, run in (("fly-lever", lever), ("fly-plain", plain)):
        metrics = fake_metrics("mulvprl", "heldout@92cfa287/seeds=0", 0)
        metrics[TRAINING_VARIANT] = training_variant(run / "head" / "best.ckpt")
        write_run(tmp_path / name, data="heldout", metrics=metrics, overrides=("threads=2",))
    flown = {
        r.path.name: r.variant for r in find_runs([tmp_path])[0] if r.path.name.startswith("fly")
    }
    assert flown == {
        "fly-lever": "data.simulate.free_view_share=0.3,threads=2",
        "fly-plain": "threads=2",
    }


def test_metrics_json_identity_wins_over_config(tmp_path: Path) -> None:
    metrics = fake_metrics("dronet_sl", "dronet", 7)
    run = load_run(
        write_run(tmp_path / "run", system="mulvprl", data="sim", seed=0, metrics=metrics)
    )
    assert (run.system, run.data, run.seed, run.status) == ("dronet_sl", "dronet", 7, "finished")


def test_missing_directory_is_a_user_error(tmp_path: Path) -> None:
    with pytest.raises(MulvprlError, match="not a directory"):
        find_run_dirs(tmp_path / "nope")
