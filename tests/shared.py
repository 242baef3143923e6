"""Helpers shared by the test folders (imported as `shared`; tests/ is on pytest's pythonpath).

Kept out of conftest.py: several folders have a conftest.py, and `from conftest import` would pick
whichever was imported first.
"""

from __future__ import annotations

import sys
from pathlib import Path

from hydra import compose, initialize_config_module
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, open_dict

import mulvprl.apps  # noqa: F401  (registers the config resolvers)

TINY_SIZE = (64, 48)  # width, height of the tiny simulator dataset


def compose_app(name: str, *overrides: str) -> DictConfig:
    """Compose the real conf/<name>.yaml with `overrides`, as the app would see it.

    The Hydra node is set as the app's runtime would set it (so that `${hydra:...}`, e.g. the
    system's name, resolves), and `system` is resolved now: a later composition replaces that
    global node.
    """
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose(name, overrides=list(overrides), return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    with open_dict(cfg):
        del cfg["hydra"]
        if "system" in cfg:
            cfg.system = cfg.system
    return cfg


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
