"""The OmegaConf resolvers that conf/ uses: run-directory names, absolute paths, the simulator
dataset's folder, the networks' input size and the precision. `register_resolvers()` registers
every one of them once; the apps call it on import."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from mulvprl.datamodules import data_preprocess, simulator_options
from mulvprl.errors import MulvprlError
from mulvprl.precision import auto_precision
from mulvprl.sim.suite import ALIASES as SUITE_ALIASES


def system_name(experiment: str | None) -> str:
    """A system's name: the name of its experiment file (the choice `experiment=NAME`), so that an
    experiment inheriting another one still names its own runs; a `/` of a choice in a
    subfolder becomes `-` (a folder name)."""
    if not experiment:
        raise MulvprlError("experiment: none chosen (expected experiment=NAME)")
    return re.sub(r"[^A-Za-z0-9._=+-]+", "-", str(experiment)).strip("-")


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


def fly_label(policy: str, ckpt: str | None, coll_ckpt: str | None = None) -> str:
    """A folder name per flying policy: the reference's name, or the checkpoint's run and a hash."""
    if policy != "model" or not ckpt:
        return str(policy)
    path = Path(str(ckpt))
    parts = [*path.parent.parent.parts[-3:], path.parent.name, path.stem]
    readable = re.sub(r"[^A-Za-z0-9._=+-]+", "_", "-".join(parts)).strip("_")[-80:]
    identity = f"{path.resolve()}|{Path(str(coll_ckpt)).resolve() if coll_ckpt else ''}"
    return f"{readable}-{hashlib.sha1(identity.encode()).hexdigest()[:8]}"


def fly_where(suite: str | None, world: str) -> str:
    """The folder of a flight below its policy's: the world, or `suite=NAME` for a suite run (an
    alias's suite: `development` flies into `suite=heldout`)."""
    return f"suite={SUITE_ALIASES.get(suite, suite)}" if suite else str(world)


def eval_dir(ckpt: str, split: str, output_dir: str) -> str:
    """`<run dir>/eval/<stage>-<checkpoint name>/<split>` for a checkpoint that mulvprl-train wrote
    into `<run dir>/<stage>/`: each checkpoint of a run keeps its own evaluation.

    Any other path (a checkpoint copied elsewhere, a mistyped path, a file that is no mulvprl
    checkpoint) gets `<output_dir>/eval/<its name and hash>/<split>`, so that nothing is created
    beside files that are no run's; the app then names what is wrong with it.
    """
    if not ckpt:  # the app then says that ckpt= is missing
        return str(Path(output_dir) / "eval" / split)
    path = Path(ckpt).resolve()
    if _trained_stage(path) == path.parent.name:
        return str(path.parent.parent / "eval" / f"{path.parent.name}-{path.stem}" / split)
    name = re.sub(r"[^A-Za-z0-9._=+-]+", "_", path.stem).strip("_") or "checkpoint"
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:8]
    return str(Path(output_dir) / "eval" / f"{name}-{digest}" / split)


def _trained_stage(path: Path) -> str | None:
    """The stage a mulvprl-train checkpoint was written by; None for anything else."""
    if not path.is_file():
        return None
    try:  # mmap: the weights are not read
        checkpoint = torch.load(path, map_location="cpu", weights_only=True, mmap=True)
        return str(checkpoint["mulvprl"]["stage"])
    except Exception:  # not a torch file, or not one of mulvprl-train
        return None


def register_resolvers() -> None:
    """Register every resolver of conf/ (idempotent)."""
    resolvers = {
        "system_name": system_name,
        "run_slug": run_slug,
        # Absolute paths in a run's saved config: its checkpoints work from any directory.
        "abspath": lambda p: str(Path(p).resolve()),
        # The networks' input (H, W), from the data config's width, height and crop; a
        # ListConfig, which OmegaConf.resolve (in instantiate) can put in place of the
        # interpolation.
        "input_size": lambda data: OmegaConf.create(list(data_preprocess(data).output_size)),
        "sqlite_url": sqlite_url,
        "sim_dataset": sim_dataset,
        "auto_precision": auto_precision,
        "fly_label": fly_label,
        "fly_where": fly_where,
        "eval_dir": eval_dir,
    }
    for name, resolver in resolvers.items():
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, resolver)
