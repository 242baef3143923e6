"""The committed results (`results/paper/<data>/`): each reported run's small outputs, so that
every generated table rebuilds from the repository alone, on any machine, without checkpoints.

A stored training run keeps what the tables read and nothing else: Hydra's record (`.hydra/`),
`metrics.json`, the test split's per-frame `predictions.csv` where mulvprl-eval put it, the
validation loss against step of each stage (`curves.csv`) and `provenance.json` (the CPU, torch
and commit that trained it). A stored flight keeps the suite run's `manifest.json`,
`flights.jsonl` and `metrics.json`. `protocol.json` is the protocol's record of its sessions.
The layout mirrors the run folders, so `find_runs` and `load_suite_run` read the store as they
read outputs/.
"""

from __future__ import annotations

import csv
import os
import shutil
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from mulvprl.compare.frames import predictions_file
from mulvprl.compare.runs import (
    CONFIG_FILE,
    FINISHED,
    HYDRA_FILE,
    OVERRIDES_FILE,
    Run,
    find_runs,
    is_mirrored,
)
from mulvprl.errors import MulvprlError
from mulvprl.run_dir import METRICS_FILE, read_json, write_json_atomic

RESULTS_DIR = Path("results")  # below a checkout's root
RUN_FILES = (CONFIG_FILE, OVERRIDES_FILE, HYDRA_FILE, Path(METRICS_FILE))
FLIGHT_FILES = ("manifest.json", "flights.jsonl", METRICS_FILE)
PROVENANCE_FILE = "provenance.json"
CURVES_FILE = "curves.csv"
RECORD_FILE = "protocol.json"
STAGE_LOG = Path("csv") / "metrics.csv"  # Lightning's CSVLogger file in each stage folder
CURVE_COLUMNS = ("stage", "step", "metric", "value")
# Provenance of a run: CPU model, torch version, commit (+ whether the tree was dirty).
Provenance = Callable[[Run], Mapping[str, Any]]


def store_dir(root: Path, data: str) -> Path:
    """Where the protocol of dataset `data` keeps its committed results below `root`."""
    return root / RESULTS_DIR / "paper" / data


def run_folder(run: Run) -> Path:
    """A stored run's folder below the store's runs/: <system>/seed=N, mirrored,seed=N for a
    Table 6 run."""
    if run.seed is None:
        raise MulvprlError(f"{run.path}: a run without a seed cannot be stored")
    return Path(run.system) / f"{'mirrored,' if is_mirrored(run) else ''}seed={run.seed}"


def collect_runs(runs_root: Path, store: Path, provenance: Provenance) -> list[Path]:
    """Copy every finished run's small outputs under `runs_root` into STORE/runs; the stored
    folders. A run stored before keeps its provenance while its metrics.json is unchanged (it
    was trained then, not now); a retrained run replaces it whole."""
    runs, _ = find_runs([runs_root]) if runs_root.is_dir() else ([], [])
    stored = []
    for run in sorted(runs, key=lambda r: str(r.path)):
        if run.status != FINISHED:
            continue
        dest = store / "runs" / run_folder(run)
        origin = read_json(dest / PROVENANCE_FILE)
        same = _same_file(run.path / METRICS_FILE, dest / METRICS_FILE)
        if dest.exists():
            shutil.rmtree(dest)
        for name in RUN_FILES:
            _copy(run.path / name, dest / name)
        predictions = predictions_file(run)
        if predictions is not None and predictions.is_file():
            _copy(predictions, dest / predictions.relative_to(run.path))
        write_curves(run, dest / CURVES_FILE)
        write_json_atomic(
            dest / PROVENANCE_FILE, dict(origin if same and origin else provenance(run))
        )
        stored.append(dest)
    return stored


def collect_flights(flight_folders: list[Path], flights_root: Path, store: Path) -> list[Path]:
    """Copy each suite run's small files (FLIGHT_FILES) into STORE/flights, at its place below
    `flights_root`; the stored folders."""
    stored = []
    for folder in flight_folders:
        dest = store / "flights" / folder.relative_to(flights_root)
        for name in FLIGHT_FILES:
            _copy(folder / name, dest / name)
        stored.append(dest)
    return stored


def stored_flights(store: Path) -> list[Path]:
    """The stored suite runs (folders with a metrics.json below STORE/flights), sorted."""
    root = store / "flights"
    return sorted(p.parent for p in root.glob(f"**/{METRICS_FILE}")) if root.is_dir() else []


# Kept beside the validation losses: how often, and how strongly, a collision output calls the
# validation split's long free views a collision (metrics.FreeSpaceAlarms), so that a training
# whose head reads free views as walls is seen at its validation, not only at its test.
FREE_VIEW_CURVES = ("val/coll_false_alarm_free", "val/coll_p_free_mean")


def write_curves(run: Run, path: Path) -> None:
    """The validation losses of each stage, and its free-view false alarms where it logs them
    (FREE_VIEW_CURVES), against the optimiser step, from the stages' CSV logs (one row per
    logged validation and metric, in training order)."""
    rows = [(stage, step, key, value) for stage, step, key, value in _val_curves(run)]
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(CURVE_COLUMNS)
        writer.writerows(rows)


def _val_curves(run: Run) -> Iterator[tuple[str, int, str, str]]:
    for stage in run.stages:
        log = run.path / stage.name / STAGE_LOG
        if not log.is_file():
            continue
        with open(log, newline="") as f:
            for row in csv.DictReader(f):
                for key, value in row.items():
                    kept = key.startswith("val/") and key.endswith("loss")
                    if (kept or key in FREE_VIEW_CURVES) and value not in ("", None):
                        yield stage.name, int(row["step"]), key, value


def read_curves(path: Path) -> list[tuple[str, int, str, float]]:
    """curves.csv as (stage, step, metric, value) rows; [] where the run stored none."""
    if not path.is_file():
        return []
    try:
        with open(path, newline="") as f:
            return [
                (r["stage"], int(r["step"]), r["metric"], float(r["value"]))
                for r in csv.DictReader(f)
            ]
    except (KeyError, ValueError) as error:
        expected = ", ".join(CURVE_COLUMNS)
        raise MulvprlError(f"{path}: unreadable curves ({error}; expected {expected})") from error


def store_bytes(store: Path) -> int:
    """The size of every file below `store` (the bound a test keeps)."""
    return sum((Path(d) / name).stat().st_size for d, _, names in os.walk(store) for name in names)


def _copy(source: Path, dest: Path) -> None:
    if not source.is_file():
        raise MulvprlError(f"{source}: missing (expected it in a finished run to store)")
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, dest)


def _same_file(a: Path, b: Path) -> bool:
    return a.is_file() and b.is_file() and a.read_bytes() == b.read_bytes()
