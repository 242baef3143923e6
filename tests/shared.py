"""Helpers shared by the test folders (imported as `shared`; tests/ is on pytest's pythonpath).

Kept out of conftest.py: several folders have a conftest.py, and `from conftest import` would pick
whichever was imported first.
"""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import DictConfig

import mulvprl.apps  # noqa: F401  (registers the config resolvers and schemas)
from mulvprl.conf import compose

TINY_SIZE = (64, 48)  # width, height of the tiny simulator dataset


def compose_app(name: str, *overrides: str) -> DictConfig:
    """Compose the real conf/<name>.yaml with `overrides`, as the app would see it.

    The Hydra node is set as the app's runtime would set it (so that `${hydra:...}`, e.g. the
    system's name, resolves), and `system` is resolved now: a later composition replaces that
    global node.
    """
    return compose(name, overrides)


def compose_config(*overrides: str) -> DictConfig:
    """Compose the real conf/train.yaml with `overrides`."""
    return compose_app("train", *overrides)


def train_command(tmp_path: Path, root: Path, *args: str, multirun: bool = False) -> list[str]:
    """The `mulvprl-train` command line on the tiny dataset `root`, writing under tmp_path."""
    return [
        sys.executable,
        "-m",
        "mulvprl.apps.train",
        *(["--multirun"] if multirun else []),
        f"paths.output_dir={tmp_path / 'outputs'}",
        f"data.root={root}",
        f"data.width={TINY_SIZE[0]}",
        f"data.height={TINY_SIZE[1]}",
        "data.simulate=null",
        "trainer.accelerator=cpu",
        "~callbacks.progress_bar",
        *args,
    ]
