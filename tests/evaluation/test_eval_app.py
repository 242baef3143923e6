"""mulvprl-eval on a tiny trained run: exact test metrics, predictions.csv, errors, loggers."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from eval_runs import compose_app, train_tiny
from hydra.utils import instantiate

from mulvprl.apps import eval as eval_app
from mulvprl.checkpoints import load_trained
from mulvprl.datamodules import read_split
from mulvprl.errors import CheckpointError, MulvprlError
from mulvprl.evaluation.run import data_config
from mulvprl.metrics import FREE_AHEAD_M
from mulvprl.tasks import STEER

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_eval_reproduces_the_runs_test_metrics_exactly(trained_run, compose_eval) -> None:
    metrics = eval_app.run_eval(compose_eval("maps=[]", "pictures=false"))
    run = trained_run["metrics"]
    test_keys = [k for k in run if k.startswith("test/")]
    assert len(test_keys) >= 10
    for key in test_keys:
        assert metrics[key] == run[key], key
    assert metrics["params/total"] == run["params/total"]
    on_disk = json.loads((Path(compose_eval().out_dir) / "metrics.json").read_text())
    assert on_disk["test/steer_rmse"] == run["test/steer_rmse"]
    assert on_disk["steer_acc_epsilon"] == {
        e: run[f"test/steer_acc_{e}"] for e in ("0.05", "0.1", "0.2")
    }
    confusion = on_disk["coll_confusion"]
    assert sum(map(sum, confusion["matrix"])) == on_disk["samples"]["coll"]
    accuracy = (confusion["tn"] + confusion["tp"]) / on_disk["samples"]["coll"]
    assert accuracy == pytest.approx(run["test/coll_acc"])
    assert on_disk["references"]["coll_majority"] in (0, 1)


def test_a_bf16_run_is_evaluated_in_its_own_precision(tiny_sim_root: Path, tmp_path: Path) -> None:
    """Lightning's precision plugin for the run's trainer.precision: the same numbers as its test,
    and not those of float32."""
    run = train_tiny(
        tiny_sim_root, tmp_path, "trainer.precision=bf16-mixed", "stages.head.trainer.max_epochs=1"
    )
    base = [f"ckpt={run['ckpt']}", "device=cpu", "maps=[]", "pictures=false"]
    same = eval_app.run_eval(compose_app("eval", *base, f"out_dir={tmp_path / 'bf16'}"))
    fp32 = eval_app.run_eval(
        compose_app("eval", *base, f"out_dir={tmp_path / 'fp32'}", "precision=32-true")
    )
    assert same["precision"] == "bf16-mixed"
    test_keys = [k for k in run["metrics"] if k.startswith("test/")]
    assert all(same[k] == run["metrics"][k] for k in test_keys)
    assert fp32["test/steer_rmse"] != run["metrics"]["test/steer_rmse"]


def test_predictions_csv_has_one_row_per_test_sample(trained_run, compose_eval) -> None:
    cfg = compose_eval("maps=[]", "pictures=false")
    eval_app.run_eval(cfg)
    with open(Path(cfg.out_dir) / "predictions.csv") as f:
        rows = list(csv.DictReader(f))
    datamodule = instantiate(load_trained(cfg.ckpt).config.data)
    datamodule.setup("test")
    dataset = datamodule.scored["testing"]
    trajectories = read_split(datamodule.root, "testing")
    assert len(rows) == len(dataset) == sum(len(t) for t in trajectories)  # every frame
    names = [t.name for t in trajectories]
    assert [r["trajectory"] for r in rows] == [names[e] for e in dataset.experiment]
    assert [int(r["frame"]) for r in rows] == dataset.index.tolist()
    np.testing.assert_array_equal(
        np.array([r["label"] for r in rows], dtype=np.float32), dataset.label
    )
    tasks = np.array([r["task"] for r in rows])
    np.testing.assert_array_equal(tasks == "steer", dataset.task_of_sample == STEER)
    coll = np.array([float(r["prediction"]) for r in rows])[tasks == "coll"]
    assert ((coll > 0) & (coll < 1)).all()
    assert {r["mirrored"] for r in rows} == {"0"}


def test_free_views_csv_traces_the_free_view_alarms(trained_run, compose_eval) -> None:
    """One row per steering frame with its distance ahead and p_coll; its free rows recount
    test/coll_false_alarm_free and its frames."""
    cfg = compose_eval("maps=[]", "pictures=false")
    metrics = eval_app.run_eval(cfg)
    with open(Path(cfg.out_dir) / "free_views.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == metrics["samples"]["steer"]
    ahead = np.array([float(r["distance_ahead_m"]) for r in rows])
    prob = np.array([float(r["coll_prob"]) for r in rows])
    free = np.array([r["free"] == "1" for r in rows])
    np.testing.assert_array_equal(free, ahead > FREE_AHEAD_M)
    assert free.sum() == metrics["test/coll_free_frames"] > 0
    assert np.mean(prob[free] >= 0.5) == pytest.approx(metrics["test/coll_false_alarm_free"])
    assert np.mean(prob[free]) == pytest.approx(metrics["test/coll_p_free_mean"], abs=1e-6)


def test_validation_split_is_prefixed_val(compose_eval) -> None:
    metrics = eval_app.run_eval(compose_eval("split=validation", "maps=[]", "pictures=false"))
    assert "val/steer_rmse" in metrics and not any(k.startswith("test/") for k in metrics)
    assert metrics["split"] == "validation"


def test_bad_checkpoint_path_is_named(compose_eval, tmp_path: Path) -> None:
    missing = tmp_path / "nowhere" / "best.ckpt"
    with pytest.raises(CheckpointError, match=str(missing)):
        eval_app.run_eval(compose_eval(f"ckpt={missing}"))
    assert not (tmp_path / "nowhere").exists()
    with pytest.raises(MulvprlError, match="ckpt: missing"):
        eval_app.run_eval(compose_app("eval", f"out_dir={tmp_path / 'eval'}"))


def test_other_split_and_wrong_image_size_are_user_errors(compose_eval, tiny_sim_root) -> None:
    with pytest.raises(MulvprlError, match="split='training'"):
        eval_app.run_eval(compose_eval("split=training"))
    with pytest.raises(MulvprlError, match=r"data: frames are \(H, W\)=\[72, 96\]"):
        eval_app.run_eval(
            compose_eval(
                "data=sim", f"data.root={tiny_sim_root}", "data.width=96", "data.height=72"
            )
        )


def test_data_override_keeps_the_systems_sequence_keys(compose_eval, tiny_sim_root) -> None:
    cfg = compose_eval("data=sim", f"data.root={tiny_sim_root}", "data.history=7")
    run_config = load_trained(cfg.ckpt).config
    data = data_config(cfg.data, run_config)
    assert data.history == run_config.data.history == 3
    assert data.root == str(tiny_sim_root)


def test_missing_viz_extra_is_a_warning_and_other_files_are_written(
    compose_eval, monkeypatch, caplog
) -> None:
    monkeypatch.setitem(sys.modules, "umap", None)  # import umap → ImportError
    cfg = compose_eval("maps=[umap]", "max_trajectories=2")
    eval_app.run_eval(cfg)
    warning = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert warning == [
        "umap map needs umap-learn: pip install 'mulvprl[viz]' "
        "(or pip install umap-learn); map skipped"
    ]
    out = Path(cfg.out_dir)
    assert not (out / "map_umap.png").exists()
    for name in ("steering_curves", "steering_histogram", "confusion_matrix"):
        assert (out / f"{name}.png").read_bytes()[:8] == PNG_SIGNATURE, name


def test_tensorboard_logger_gets_metrics_and_images(compose_eval) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    cfg = compose_eval("logger=tensorboard", "maps=[]")
    eval_app.run_eval(cfg)
    events = EventAccumulator(str(Path(cfg.out_dir) / "tensorboard")).Reload()
    assert set(events.Tags()["images"]) == {
        "eval/steering_curves",
        "eval/steering_histogram",
        "eval/confusion_matrix",
    }
    assert "test/steer_rmse" in events.Tags()["scalars"]


def test_cli_writes_into_the_run_dir_without_a_hydra_folder(trained_run) -> None:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    command = [
        sys.executable,
        "-m",
        "mulvprl.apps.eval",
        f"ckpt={trained_run['ckpt']}",
        "pictures=false",
    ]
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    out = trained_run["run_dir"] / "eval" / "head-best" / "testing"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["test/steer_rmse"] == trained_run["metrics"]["test/steer_rmse"]
    assert not list(trained_run["run_dir"].rglob(".hydra"))

    bad = str(trained_run["run_dir"] / "head" / "nope.ckpt")
    result = subprocess.run(
        [sys.executable, "-m", "mulvprl.apps.eval", f"ckpt={bad}"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert lines[-1] == f"error: {bad}: checkpoint not found"


@pytest.mark.slow
def test_wandb_offline_run_gets_the_pictures(compose_eval) -> None:
    cfg = compose_eval("logger=wandb", "maps=[]")
    eval_app.run_eval(cfg)
    runs = list((Path(cfg.out_dir) / "wandb").glob("offline-run-*"))
    assert len(runs) == 1
    images = {p.name.split("_")[0] for p in runs[0].rglob("media/images/eval/*.png")}
    assert images == {"steering", "confusion"}
    assert (Path(cfg.out_dir) / "wandb_id").read_text().strip() in runs[0].name


def test_steering_only_system_has_no_collision_outputs(tiny_sim_root, tmp_path: Path) -> None:
    run = train_tiny(tiny_sim_root, tmp_path / "train", "experiment=nvidia_cnn_sl")
    cfg = compose_app("eval", f"ckpt={run['ckpt']}", f"out_dir={tmp_path / 'eval'}", "maps=[]")
    metrics = eval_app.run_eval(cfg)
    test_keys = [k for k in run["metrics"] if k.startswith("test/")]
    assert test_keys and all(metrics[k] == run["metrics"][k] for k in test_keys)
    assert not any(k.startswith("test/coll") for k in metrics) and "coll_confusion" not in metrics
    assert not (tmp_path / "eval" / "confusion_matrix.png").exists()
    with open(tmp_path / "eval" / "predictions.csv") as f:
        rows = list(csv.DictReader(f))
    assert {r["prediction"] for r in rows if r["task"] == "coll"} == {""}


def test_a_stage_one_checkpoint_names_the_final_stage(trained_run, compose_eval) -> None:
    from mulvprl.apps import export as export_app
    from mulvprl.checkpoints import load_policy

    stage_one = trained_run["run_dir"] / "contrastive" / "best.ckpt"
    expected = (
        f"stage 'contrastive'.*final stage 'head': {trained_run['run_dir'] / 'head' / 'best.ckpt'}"
    )
    with pytest.raises(CheckpointError, match=expected):
        eval_app.run_eval(compose_eval(f"ckpt={stage_one}"))
    with pytest.raises(CheckpointError, match=expected):
        load_policy(str(stage_one))
    with pytest.raises(CheckpointError, match=expected):
        export_app.export_checkpoint(compose_app("export", f"ckpt={stage_one}"))


def test_each_checkpoint_keeps_its_own_evaluation(trained_run) -> None:
    stage_dir = trained_run["run_dir"] / "head"
    numbered = stage_dir / "best-000.ckpt"  # as a stage of an older mulvprl has it
    shutil.copyfile(stage_dir / "best.ckpt", numbered)
    out_dirs = []
    for ckpt in (stage_dir / "best.ckpt", numbered, stage_dir / "last.ckpt"):
        cfg = compose_app("eval", f"ckpt={ckpt}", "device=cpu", "maps=[]", "pictures=false")
        eval_app.run_eval(cfg)
        out_dirs.append(Path(cfg.out_dir))
    run_dir = trained_run["run_dir"].resolve()
    assert out_dirs[0] == run_dir / "eval" / "head-best" / "testing"
    assert out_dirs[2] == run_dir / "eval" / "head-last" / "testing"
    assert len(set(out_dirs)) == 3
    for out in out_dirs:
        assert json.loads((out / "metrics.json").read_text())["ckpt"].endswith(".ckpt")
    assert json.loads((out_dirs[2] / "metrics.json").read_text())["ckpt"].endswith("last.ckpt")


def test_stale_pictures_of_an_earlier_evaluation_are_removed(compose_eval) -> None:
    cfg = compose_eval("maps=[]")
    out = Path(cfg.out_dir)
    out.mkdir(parents=True)
    (out / "map_umap.png").write_bytes(PNG_SIGNATURE)  # drawn by an earlier run with maps=[umap]
    (out / "notes.txt").write_text("the user's own file")
    eval_app.run_eval(cfg)
    assert not (out / "map_umap.png").exists()
    assert (out / "notes.txt").is_file()
    assert (out / "steering_curves.png").read_bytes().startswith(PNG_SIGNATURE)


def test_eval_builds_its_loggers_with_the_training_builder(compose_eval, monkeypatch) -> None:
    # Issue 14: the logger builder existed twice (apps/loggers.py and apps/eval.py).
    from mulvprl.training import loggers

    jobs = []

    def spy(logger_cfg, job, resume_step=None):
        jobs.append(job)
        return loggers.build_loggers(logger_cfg, job, resume_step)

    monkeypatch.setattr(eval_app, "build_loggers", spy)
    cfg = compose_eval("logger=csv", "pictures=false")
    eval_app.run_eval(cfg)
    (job,) = jobs
    assert job.log_dir == Path(cfg.out_dir) and job.job_type == "eval"
    assert job.name == f"eval-{cfg.split}" and cfg.split in job.tags
    with open(Path(cfg.out_dir) / "csv" / "metrics.csv", newline="") as f:
        assert "test/steer_rmse" in next(csv.DictReader(f))
