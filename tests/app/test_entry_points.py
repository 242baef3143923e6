"""Every app's command line: paths that contain `=`, and output folders that cannot be written."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from mulvprl.apps.cli import quote_path_values

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}


def app(name: str, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", f"mulvprl.apps.{name}", *args]
    return subprocess.run(command, capture_output=True, text=True, env=ENV, cwd=cwd, timeout=300)


def test_values_with_equals_are_quoted_for_hydra(tmp_path: Path) -> None:
    run = tmp_path / "data.batch_size=4,seed=1"
    (run / "head").mkdir(parents=True)
    (run / "head" / "best.ckpt").touch()
    ckpt = f"{run}/head/best.ckpt"
    assert quote_path_values(["ckpt=runs/seed=1/head/best.ckpt", "world=corridor1"]) == [
        "ckpt='runs/seed=1/head/best.ckpt'",
        "world=corridor1",
    ]
    # One path in a run, even with commas; in a sweep the commas of existing paths stay inside.
    assert quote_path_values([f"ckpt={ckpt}"]) == [f"ckpt='{ckpt}'"]
    assert quote_path_values(["-m", f"ckpt={ckpt},a/x=1.ckpt", "seed=0,1"]) == [
        "-m",
        f"ckpt='{ckpt}','a/x=1.ckpt'",
        "seed=0,1",
    ]
    untouched = [
        "+data.root='a=b'",
        "hydra.sweeper.params.x=range(start=1,stop=3)",
        "out_dir=${oc.env:X,a=b}",
        "--config-dir",
        "conf/a=b",
        "maps=[]",
    ]
    assert quote_path_values(untouched) == untouched


@pytest.mark.parametrize(
    ("name", "override"),
    [("train", "data.root"), ("eval", "ckpt"), ("fly", "ckpt"), ("export", "ckpt")],
)
def test_path_arguments_with_equals_reach_the_app(tmp_path: Path, name: str, override: str) -> None:
    # Hydra used to reject these before the app ran: "mismatched input '=' expecting <EOF>".
    missing = tmp_path / "runs" / "seed=1" / "head" / "best.ckpt"
    extra = {"train": ["data.simulate=null"], "export": []}.get(name, [])  # no dataset recorded
    outputs = [] if name == "export" else [f"paths.output_dir={tmp_path / 'outputs'}"]
    result = app(name, f"{override}={missing}", *outputs, *extra)
    assert result.returncode == 1, result.stderr[-2000:]
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: ") and str(missing) in last


def test_simulate_writes_into_a_folder_named_with_equals(tmp_path: Path) -> None:
    out = tmp_path / "scale=tiny"
    result = app("simulate", f"out={out}", "scale=tiny", "width=32", "height=24", "progress=false")
    assert result.returncode == 0, result.stderr[-2000:]
    assert (out / "training").is_dir()


@pytest.mark.parametrize(
    ("name", "args"),
    [
        ("train", ["paths.output_dir={blocked}", "data.simulate=null"]),
        ("train", ["-m", "paths.output_dir={blocked}", "data.simulate=null", "seed=1,2"]),
        ("eval", ["ckpt=whatever.ckpt", "out_dir={blocked}"]),
        ("fly", ["policy=expert", "paths.output_dir={blocked}"]),
        ("export", ["ckpt=whatever.ckpt", "out={blocked}"]),
        ("simulate", ["out={blocked}", "scale=tiny"]),
        ("video", ["whatever.ckpt", "footage", "--out", "{blocked}"]),
        ("compare", ["{tmp}", "--out", "{blocked}"]),
    ],
)
def test_unwritable_output_is_one_line_naming_it(tmp_path: Path, name: str, args: list[str]):
    # A folder under a regular file cannot be created, even by root (who ignores permissions).
    (tmp_path / "file").write_text("not a folder")
    blocked = tmp_path / "file" / "outputs"
    args = [a.format(blocked=blocked, tmp=tmp_path) for a in args]
    result = app(name, *args, cwd=tmp_path)
    assert result.returncode == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr, result.stderr[-2000:]
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: ") and f"{tmp_path / 'file'} is a file" in last, last
