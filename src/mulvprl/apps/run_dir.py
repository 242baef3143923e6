"""Deterministic run directories and the files that say how far a run got."""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import logging
import os
import re
import shutil
import socket
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

import torch
from omegaconf import OmegaConf

from mulvprl.compare.runs import system_name
from mulvprl.datamodules import data_preprocess, simulator_options
from mulvprl.errors import MulvprlError
from mulvprl.precision import auto_precision

log = logging.getLogger(__name__)

METRICS_FILE = "metrics.json"
STAGE_DONE_FILE = "done.json"
LOCK_FILE = ".lock"


class RunLockedError(MulvprlError):
    """Another process is running in this run directory."""


def run_slug(override_dirname: str) -> str:
    """A folder name for a set of overrides: readable, filesystem-safe, bounded in length."""
    if not override_dirname:
        return "default"
    slug = re.sub(r"[^A-Za-z0-9._=,+-]+", "_", override_dirname).strip("_")
    if len(slug) > 96:
        digest = hashlib.sha1(override_dirname.encode()).hexdigest()[:10]
        slug = f"{slug[:80]}-{digest}"
    return slug


def sqlite_url(path: str) -> str:
    """`sqlite:///<absolute path>` of a database file, its folder created (SQLite does not)."""
    file = Path(path).resolve()
    file.parent.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{file}"


def sim_dataset(simulate: Any, width: int, height: int) -> str:
    """The simulator dataset's folder name for `data.simulate` at width × height: readable, with a
    hash of every recorder option (`small-s0-128x96-1a2b3c4d`)."""
    if simulate is None:
        raise MulvprlError(
            "data.root: data.simulate is null, so no simulator dataset; set data.root"
        )
    values = (
        OmegaConf.to_container(simulate, resolve=True)
        if OmegaConf.is_config(simulate)
        else simulate
    )
    return simulator_options(values, int(width), int(height)).folder_name


def register_resolvers() -> None:
    if not OmegaConf.has_resolver("system_name"):
        OmegaConf.register_new_resolver("system_name", system_name)
    if not OmegaConf.has_resolver("run_slug"):
        OmegaConf.register_new_resolver("run_slug", run_slug)
    if not OmegaConf.has_resolver("abspath"):
        # Absolute paths in a run's saved config: its checkpoints work from any directory.
        OmegaConf.register_new_resolver("abspath", lambda p: str(Path(p).resolve()))
    if not OmegaConf.has_resolver("input_size"):
        # The networks' input (H, W), from the data config's width, height and crop; a ListConfig,
        # which OmegaConf.resolve (in instantiate) can put in place of the interpolation.
        OmegaConf.register_new_resolver(
            "input_size", lambda data: OmegaConf.create(list(data_preprocess(data).output_size))
        )
    if not OmegaConf.has_resolver("sqlite_url"):
        OmegaConf.register_new_resolver("sqlite_url", sqlite_url)
    if not OmegaConf.has_resolver("sim_dataset"):
        OmegaConf.register_new_resolver("sim_dataset", sim_dataset)
    if not OmegaConf.has_resolver("auto_precision"):
        OmegaConf.register_new_resolver("auto_precision", auto_precision)


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    """Write JSON to a temporary file and rename it into place: readers never see half a file."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "w") as f:
            json.dump(data, f, indent=2, sort_keys=True)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise MulvprlError(f"{path}: could not write ({error.strerror})") from error
    os.replace(tmp, path)


def resumable_checkpoint(stage_dir: Path) -> Path | None:
    """The newest readable checkpoint of a stage (`last.ckpt`, or a SLURM requeue's `hpc_ckpt_*`);
    an unreadable one (torn by a crash or a full disk) is skipped with a warning."""
    checkpoints = sorted(stage_dir.glob("*.ckpt"), key=lambda p: p.stat().st_mtime_ns, reverse=True)
    for path in checkpoints:
        try:
            torch.load(path, map_location="cpu", weights_only=True, mmap=True)
            return path
        except Exception as error:
            log.warning(f"{path}: unreadable checkpoint ({type(error).__name__}: {error}); skipped")
    return None


def read_json(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def checkpoint_step(path: Path) -> int:
    """The global step a checkpoint was taken at (where its resumed run logs from)."""
    return int(torch.load(path, map_location="cpu", weights_only=True, mmap=True)["global_step"])


@contextlib.contextmanager
def run_lock(run_dir: Path) -> Iterator[None]:
    """Hold the run directory for this process, or fail naming the process that holds it.

    An flock on an open file: the kernel releases it when its holder dies (SIGKILL included), so
    a stale lock is never in the way. The processes that Lightning's DDP launcher starts (ranks
    > 0) join the rank-0 holder and do not call this.
    """
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / LOCK_FILE
    with open(path, "a+") as f:
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "another process"
            raise RunLockedError(
                f"{run_dir}: in use by {holder}; wait for that run to end or stop it"
            ) from None
        write_holder(f)
        try:
            yield
        finally:
            f.truncate(0)


def write_holder(f: IO[str]) -> None:
    since = time.strftime("%Y-%m-%d %H:%M:%S %Z", time.localtime())
    f.seek(0)
    f.truncate()
    f.write(f"pid {os.getpid()} on {socket.gethostname()} since {since}\n")
    f.flush()


def discard_failed_start(run_dir: Path, output_dir: Path, own: Iterable[str]) -> bool:
    """Remove what a command that failed before its first checkpoint left in `run_dir`, so that
    `mulvprl-compare` does not list it; a folder with a checkpoint or results is kept.

    Only `own` entries (Hydra's and the app's files) are removed, and a folder only when that
    leaves it empty, then its empty parents up to `output_dir`: nothing a user put there goes.
    """
    if not run_dir.is_dir() or (run_dir / METRICS_FILE).exists():
        return False
    if any(run_dir.rglob("*.ckpt")):
        return False
    for name in own:
        path = run_dir / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    output_dir = output_dir.resolve()
    folder = run_dir.resolve()
    while True:
        try:
            folder.rmdir()
        except OSError:  # not empty: something else lives there
            break
        folder = folder.parent
        if folder == output_dir or output_dir not in folder.parents:
            break
    return True
