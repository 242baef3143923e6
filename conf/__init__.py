"""Hydra configs, a package so the apps find them as pkg://mulvprl.conf wherever installed.

`register_schemas()` (the apps call it) adds the structured configs of the library's options
records (conf/schemas.py); `compose` gives a run config from Python, as the app would see it.
"""

from __future__ import annotations

from collections.abc import Sequence

from omegaconf import DictConfig, open_dict

from mulvprl.conf.schemas import register_schemas

__all__ = ["compose", "register_schemas"]


def compose(name: str, overrides: Sequence[str] = ()) -> DictConfig:
    """conf/<name>.yaml composed with `overrides`, e.g. `compose("train", ["seed=1"])` for
    `mulvprl.training.train_run`: the `${hydra:...}` values (the system's name) resolved as the
    app would resolve them."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.hydra_config import HydraConfig

    from mulvprl.resolvers import register_resolvers

    register_resolvers()
    register_schemas()
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = hydra_compose(name, overrides=list(overrides), return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    with open_dict(cfg):
        del cfg["hydra"]
        if "system" in cfg:
            cfg.system = cfg.system
    return cfg
