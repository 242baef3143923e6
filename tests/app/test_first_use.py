"""Issue 24, first use without surprises: one-line errors naming the key, nothing written outside
paths.output_dir and the paths the user names, no folder left by a failed run, and the cleanup
that README documents."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from shared import compose_app, compose_config

from mulvprl.apps import video
from mulvprl.apps.user_errors import find_user_error
from mulvprl.control.runs import FlightOptions
from mulvprl.errors import MulvprlError
from mulvprl.resolvers import eval_dir
from mulvprl.training.run_checks import check_run_config

REPO = Path(__file__).resolve().parents[2]
# Without the variables of a `make test` that runs these tests: a sub-make would print its
# "Entering directory" lines.
ENV = {
    **{k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MAKELEVEL", "MFLAGS")},
    "OMP_NUM_THREADS": "1",
}


def test_a_stage_without_epochs_names_the_stage_key() -> None:
    cfg = compose_config("stages.head.trainer.max_epochs=0")
    with pytest.raises(MulvprlError, match=r"^stages\.head\.trainer\.max_epochs=0: stage head"):
        check_run_config(cfg)
    cfg = compose_config("trainer.max_epochs=-1", "trainer.max_steps=5")
    check_run_config(cfg)  # -1 with a step limit ends
    with pytest.raises(MulvprlError, match=r"^trainer\.max_steps=0: stage contrastive"):
        check_run_config(compose_config("trainer.max_steps=0"))
    with pytest.raises(MulvprlError, match=r"^trainer\.limit_train_batches=0: stage contrastive"):
        check_run_config(compose_config("trainer.limit_train_batches=0"))


@pytest.mark.parametrize(
    ("override", "expected"),
    [("threads=0", "threads=0: expected an integer >= 1"), ("threads=abc", "threads='abc'")],
)
def test_fly_threads_are_checked(override: str, expected: str) -> None:
    with pytest.raises(MulvprlError, match=re.escape(expected)):
        FlightOptions.from_mapping(compose_app("fly", override))


def test_a_trainer_argument_missing_from_the_config_is_added_with_plus() -> None:
    """`trainer.fast_dev_run=1`: the Trainer takes it, trainer/default.yaml lacks it."""
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException) as raised:
        compose_config("trainer.fast_dev_run=1")
    assert str(find_user_error(raised.value)) == (
        "trainer.fast_dev_run: not in the config files; +trainer.fast_dev_run=... adds it "
        "(Trainer takes it)"
    )
    with pytest.raises(ConfigCompositionException) as raised:
        compose_config("sed=1")
    assert str(find_user_error(raised.value)) == "sed: no such setting (did you mean seed?)"


def test_eval_goes_into_the_run_dir_only_for_a_checkpoint_in_it(tmp_path: Path) -> None:
    outputs = tmp_path / "outputs"
    in_run = tmp_path / "run" / "head" / "best.ckpt"
    in_run.parent.mkdir(parents=True)
    torch.save({"mulvprl": {"stage": "head"}}, in_run)
    assert eval_dir(str(in_run), "testing", str(outputs)) == str(
        tmp_path / "run" / "eval" / "head-best" / "testing"
    )
    copied = tmp_path / "models" / "best.ckpt"  # a checkpoint out of its run dir
    copied.parent.mkdir()
    copied.write_bytes(in_run.read_bytes())
    not_one = tmp_path / "head" / "notackpt.ckpt"  # no checkpoint, in a folder named like a stage
    not_one.parent.mkdir()
    not_one.write_text("not a checkpoint")
    for path in (copied, not_one, tmp_path / "missing.ckpt", REPO / "README.md"):
        out = Path(eval_dir(str(path), "testing", str(outputs)))
        assert out.parent.parent == outputs / "eval" and out.name == "testing", path
    assert eval_dir("", "testing", str(outputs)) == str(outputs / "eval" / "testing")


@pytest.mark.parametrize("ckpt", ["notackpt.ckpt", "no-such.ckpt"])
def test_a_failed_eval_leaves_no_folder(tmp_path: Path, ckpt: str) -> None:
    user = tmp_path / "user"  # the user's files, where the bad checkpoint lies
    user.mkdir()
    (user / "notackpt.ckpt").write_text("not a checkpoint")
    temporary = tmp_path / "tmp"  # the system temporary folder, where eval used to write
    temporary.mkdir()
    outputs = tmp_path / "outputs"
    command = [sys.executable, "-m", "mulvprl.apps.eval", f"ckpt={user / ckpt}"]
    result = subprocess.run(
        [*command, f"paths.output_dir={outputs}"],
        capture_output=True,
        text=True,
        env={**ENV, "TMPDIR": str(temporary)},
        timeout=300,
    )
    assert result.returncode == 1
    assert result.stderr.strip().splitlines()[-1].startswith(f"error: {user / ckpt}: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tmp", "user"]
    assert [p.name for p in user.iterdir()] == ["notackpt.ckpt"]
    assert not any(temporary.iterdir())


def test_a_failed_video_leaves_no_folder(tmp_path: Path) -> None:
    (tmp_path / "notackpt.ckpt").write_text("not a checkpoint")
    out = tmp_path / "videos" / "mine"
    with pytest.raises(SystemExit) as exit_info:
        video.main([str(tmp_path / "notackpt.ckpt"), str(tmp_path), "--out", str(out)])
    assert exit_info.value.code == 1
    assert not (tmp_path / "videos").exists()


def test_make_clean_outputs_removes_datasets_and_caches_only() -> None:
    result = subprocess.run(
        ["make", "--no-print-directory", "-n", "clean-outputs", "OUTPUTS=/x/outputs"],
        cwd=REPO,
        capture_output=True,
        text=True,
        env=ENV,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["rm", "-rf", "/x/outputs/datasets", "/x/outputs/cache"]


def test_make_clean_checkpoints_keeps_best_and_last(tmp_path: Path) -> None:
    stage = tmp_path / "outputs" / "runs" / "mulvprl" / "sim" / "default" / "head"
    stage.mkdir(parents=True)
    for name in ("best.ckpt", "last.ckpt", "best-003.ckpt", "hpc_ckpt_2.ckpt", "done.json"):
        (stage / name).write_text("x")
    result = subprocess.run(
        ["make", "--no-print-directory", "-s", "-f", str(REPO / "Makefile"), "clean-checkpoints"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**ENV, "MULVPRL_ROOT": str(tmp_path)},
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in stage.iterdir()) == ["best.ckpt", "done.json", "last.ckpt"]
    assert "best-003.ckpt" in result.stdout and "hpc_ckpt_2.ckpt" in result.stdout


def test_readme_documents_the_cleanup() -> None:
    readme = (REPO / "README.md").read_text()
    assert "make clean-outputs" in readme and "make clean-checkpoints" in readme
