"""Deterministic run directories and the files that say how far a run got."""

from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import os
import shutil
import socket
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

import torch

from mulvprl.errors import MulvprlError

log = logging.getLogger(__name__)

METRICS_FILE = "metrics.json"
STAGE_DONE_FILE = "done.json"
LOCK_FILE = ".lock"
# `<run dir>/.previous-<time>/`: the run that a `resume=false` run replaces, until that one ends
PREVIOUS_PREFIX = ".previous-"


class RunLockedError(MulvprlError):
    """Another process is running in this run directory."""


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


def checkpoint_config(path: Path) -> dict[str, Any] | None:
    """The resolved run config a checkpoint was trained with (what its loggers got as
    hyperparameters); None for a checkpoint without one."""
    info = torch.load(path, map_location="cpu", weights_only=True, mmap=True).get("mulvprl")
    return info["config"] if isinstance(info, dict) else None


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


@contextlib.contextmanager
def replacing_run(run_dir: Path, own: Iterable[str], enabled: bool = True) -> Iterator[None]:
    """Train a run again in place (`resume=false`) without risking the one already there.

    The `own` entries of `run_dir` (its stage folders, metrics.json) are moved into
    `<run dir>/.previous-<time>/` first, so the new run writes the same paths the old one did;
    once the body returns they are deleted, and if it raises (KeyboardInterrupt included) what
    the new run wrote there is removed and the old entries are moved back. A folder left by a
    killed process is named in a warning, never deleted. `enabled` false only does that warning.
    """
    for stale in sorted(run_dir.glob(PREVIOUS_PREFIX + "*")):
        log.warning(
            f"{stale}: an earlier run set aside by a resume=false run that did not end; move its "
            f"contents back into {run_dir} to restore it, or delete it"
        )
    present = [name for name in own if (run_dir / name).exists() or (run_dir / name).is_symlink()]
    if not enabled or not present:
        yield
        return
    stamp = PREVIOUS_PREFIX + time.strftime("%Y%m%d-%H%M%S")
    aside = next(
        run_dir / name
        for name in (stamp, *(f"{stamp}-{n}" for n in range(1, 100)))
        if not (run_dir / name).exists()
    )
    aside.mkdir()
    for name in present:
        os.replace(run_dir / name, aside / name)
    log.info(f"Set the earlier run aside in {aside}: deleted when this run ends, else put back")
    try:
        yield
    except BaseException:
        for name in own:
            _remove(run_dir / name)
        for name in present:
            os.replace(aside / name, run_dir / name)
        aside.rmdir()
        log.info(f"Put the earlier run back into {run_dir}: the new run failed")
        raise
    shutil.rmtree(aside, ignore_errors=True)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)
