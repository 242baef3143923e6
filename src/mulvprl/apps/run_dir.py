"""Deterministic run directories and the files that say how far a run got."""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from mulvprl.errors import MulvprlError
from mulvprl.precision import auto_precision

log = logging.getLogger(__name__)

METRICS_FILE = "metrics.json"
STAGE_DONE_FILE = "done.json"


def run_slug(override_dirname: str) -> str:
    """A folder name for a set of overrides: readable, filesystem-safe, bounded in length."""
    if not override_dirname:
        return "default"
    slug = re.sub(r"[^A-Za-z0-9._=,+-]+", "_", override_dirname).strip("_")
    if len(slug) > 96:
        digest = hashlib.sha1(override_dirname.encode()).hexdigest()[:10]
        slug = f"{slug[:80]}-{digest}"
    return slug


def register_resolvers() -> None:
    if not OmegaConf.has_resolver("run_slug"):
        OmegaConf.register_new_resolver("run_slug", run_slug)
    if not OmegaConf.has_resolver("abspath"):
        # Absolute paths in a run's saved config: its checkpoints work from any directory.
        OmegaConf.register_new_resolver("abspath", lambda p: str(Path(p).resolve()))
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
