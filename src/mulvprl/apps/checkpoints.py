"""Rebuild a trained system from one checkpoint of `mulvprl-train` (for eval, flight, export), and
the flying policy of one (for mulvprl-fly and mulvprl-video)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import lightning.pytorch as pl
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from mulvprl.control.policies import LoadedPolicy, TrainedModel, flying_policy
from mulvprl.errors import CheckpointError


@dataclass
class TrainedSystem:
    """A stage module with its trained weights (in eval mode), and the run config it came from."""

    module: pl.LightningModule
    config: DictConfig
    stage: str
    path: Path


def load_trained(path: str | Path, map_location: str = "cpu") -> TrainedSystem:
    """Load `path` (a `.ckpt` written by mulvprl-train); every weight must match its system."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        checkpoint = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as error:  # truncated or not a torch file at all
        raise CheckpointError(f"{path}: unreadable checkpoint ({type(error).__name__})") from None
    info = checkpoint.get("mulvprl")
    if info is None:
        raise CheckpointError(f"{path}: not a mulvprl-train checkpoint (no run config in it)")
    config = OmegaConf.create(info["config"])
    # Checkpoints from before the frame size was derived from width/height/crop carry it as
    # data.image_size (checked equal when they were trained); the datamodule takes it no more.
    config.data.pop("image_size", None)
    final = list(config.stages)[-1]
    if info["stage"] != final:
        # An earlier stage (stage I's representation) has no policy to evaluate, fly or export.
        stage_dir = path.resolve().parent
        suggestion = (
            stage_dir.parent / final / "best.ckpt" if stage_dir.name == info["stage"] else None
        )
        raise CheckpointError(
            f"{path}: a checkpoint of stage {info['stage']!r}, which has no policy; use the "
            f"run's final stage {final!r}: {suggestion or f'<run dir>/{final}/best.ckpt'}"
        )
    module = instantiate(config.stages[info["stage"]].module)
    try:
        module.load_state_dict(checkpoint["state_dict"], strict=True)
    except RuntimeError as error:
        raise CheckpointError(f"{path}: weights do not match its system ({error})") from None
    module.eval()
    return TrainedSystem(module=module, config=config, stage=info["stage"], path=path)


def trained_model(trained: TrainedSystem, key: str) -> TrainedModel:
    """What a flight needs of a loaded checkpoint; `key` (ckpt, coll_ckpt) names it in messages."""
    system = str(trained.config.get("system", "model"))
    return TrainedModel(trained.module, trained.config.data, system, f"{key}={trained.path}")


def load_policy(
    ckpt: str | Path,
    coll_ckpt: str | Path | None = None,
    warmup: str = "zeros",
    streaming: bool = True,
    streams: int = 1,
) -> LoadedPolicy:
    """The streaming policy of a checkpoint on `streams` cameras; a system without a collision
    head needs coll_ckpt."""
    model = trained_model(load_trained(ckpt), "ckpt")
    coll = trained_model(load_trained(coll_ckpt), "coll_ckpt") if coll_ckpt else None
    return flying_policy(model, coll, warmup, streaming, streams)
