"""Settings of a run that Lightning accepts but that cannot give a trained system: a stage with no
epoch or step to train (it would leave no checkpoint for the next stage), one that would train
without end, a seed that is no integer. Refused before any data is read, naming the key."""

from __future__ import annotations

import numbers

from omegaconf import DictConfig

from mulvprl.errors import MulvprlError, integer
from mulvprl.training.stages import stage_trainer_config


def check_run_config(cfg: DictConfig) -> None:
    """A one-line MulvprlError for the first such setting of `cfg` (a composed run config)."""
    integer(cfg.seed, "seed", 0)
    for name, stage_cfg in cfg.stages.items():
        trainer = stage_trainer_config(cfg, stage_cfg)

        def key(setting: str, stage: str = name) -> str:
            return _key(cfg, stage, setting)

        steps = trainer.get("max_steps")
        steps = -1 if steps is None else integer(steps, key("max_steps"), -1)
        if steps == 0:
            raise MulvprlError(
                f"{key('max_steps')}=0: stage {name} would train no step (expected >= 1, or -1 "
                "for no step limit)"
            )
        epochs = trainer.get("max_epochs")
        if epochs is not None:  # None: Lightning stops at max_steps, else after 1000 epochs
            epochs = integer(epochs, key("max_epochs"), -1)
            if epochs == 0:
                raise MulvprlError(
                    f"{key('max_epochs')}=0: stage {name} would train no epoch and leave no "
                    f"checkpoint (expected >= 1, or -1 with {key('max_steps')} >= 1)"
                )
            if epochs == -1 and steps == -1:
                raise MulvprlError(
                    f"{key('max_epochs')}=-1: stage {name} would train without end (expected "
                    f">= 1, or -1 with {key('max_steps')} >= 1)"
                )
        batches = trainer.get("limit_train_batches")
        if isinstance(batches, numbers.Real) and not isinstance(batches, bool) and batches == 0:
            raise MulvprlError(
                f"{key('limit_train_batches')}={batches}: stage {name} would train no batch "
                "(expected a number > 0, or null for every batch)"
            )


def _key(cfg: DictConfig, stage: str, setting: str) -> str:
    """The key that sets `setting` for `stage`: trainer.<setting> wins over the stage's own."""
    if cfg.trainer.get(setting) is not None:
        return f"trainer.{setting}"
    return f"stages.{stage}.trainer.{setting}"
