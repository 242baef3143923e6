"""What exact resume needs beyond Lightning's own checkpoint: RNG states, the sampler position, and
checkpoint files that are never half-written."""

from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import numpy as np
import torch
from lightning.pytorch.callbacks import ModelCheckpoint
from lightning.pytorch.plugins.io import TorchCheckpointIO

from mulvprl.errors import CheckpointError, MulvprlError


def numpy_state_to_tensors(state: tuple) -> tuple:
    # Checkpoints hold tensors and plain types only: they load with torch.load(weights_only=True).
    name, keys, pos, has_gauss, cached = state
    return name, torch.from_numpy(keys.astype(np.int64)), int(pos), int(has_gauss), float(cached)


def numpy_state_from_tensors(state: tuple) -> tuple:
    name, keys, pos, has_gauss, cached = state
    return name, keys.numpy().astype(np.uint32), pos, has_gauss, cached


class ResumeState(pl.Callback):
    """Saves the RNG states with every checkpoint and restores them when training resumes, so
    that a resumed run draws (dropout, augmentation) exactly like an uninterrupted one. The sample
    order is a pure function of seed and epoch, positioned by the DataModule."""

    def __init__(self) -> None:
        self._pending: dict[str, Any] | None = None

    def state_dict(self) -> dict[str, Any]:
        state: dict[str, Any] = {
            "python": random.getstate(),
            # The legacy global generator is what third-party code draws from.
            "numpy": numpy_state_to_tensors(np.random.get_state()),  # noqa: NPY002
            "torch": torch.get_rng_state(),
        }
        if torch.cuda.is_available():
            state["cuda"] = torch.cuda.get_rng_state_all()
        return state

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        # Applied at on_train_start, after everything that set-up may draw.
        self._pending = state_dict

    def on_train_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if self._pending is None:
            return
        random.setstate(self._pending["python"])
        np.random.set_state(numpy_state_from_tensors(self._pending["numpy"]))  # noqa: NPY002
        torch.set_rng_state(self._pending["torch"])
        if "cuda" in self._pending and torch.cuda.is_available():
            torch.cuda.set_rng_state_all(self._pending["cuda"])
        self._pending = None


class AtomicCheckpointIO(TorchCheckpointIO):
    """Writes each checkpoint to a temporary file and renames it into place, so a crash while
    writing never leaves a truncated `last.ckpt` behind."""

    def save_checkpoint(
        self, checkpoint: dict[str, Any], path: str | Path, storage_options: Any = None
    ) -> None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp")
        try:
            super().save_checkpoint(checkpoint, tmp, storage_options)
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
        except (OSError, RuntimeError) as error:  # torch.save reports a full disk as either
            tmp.unlink(missing_ok=True)
            reason = getattr(error, "strerror", None) or str(error).splitlines()[0]
            raise CheckpointError(
                f"{path}: could not write the checkpoint ({reason}); the previous one is kept"
            ) from error
        os.replace(tmp, path)


class BestCheckpoint(ModelCheckpoint):
    """The best checkpoint so far as `<stage>/best.ckpt`, one file under a name that commands and
    docs can give before the run ends: each new best replaces it in one rename
    (AtomicCheckpointIO), so a reader never sees half a file.

    A stage of an older mulvprl also has the epoch-numbered file it was a hard link to
    (`best-003.ckpt`); resumed, such a stage removes that file at its next best.
    """

    STABLE_NAME = "best.ckpt"

    def __init__(self, **kwargs: Any) -> None:
        # Always the one name: no epoch or metric in it, no `best-v1.ckpt` beside an older one.
        top_k = kwargs.get("save_top_k", 1)
        if top_k not in (0, 1):
            raise MulvprlError(
                f"callbacks.best_checkpoint.save_top_k={top_k}: expected 1 (best.ckpt is one "
                "file) or 0 (none: the stage's last.ckpt is its best)"
            )
        kwargs.update(filename=Path(self.STABLE_NAME).stem, enable_version_counter=False)
        super().__init__(**kwargs)


class LastCheckpoint(ModelCheckpoint):
    """`last.ckpt` every `every_n_train_steps` steps and at the end of every epoch.

    Lightning (2.6) does not resume correctly from a checkpoint taken on the last batch of an
    epoch (it ends training there), so that step is left to the epoch-end save, which comes after
    validation and resumes exactly.
    """

    def __init__(self, dirpath: str, every_n_train_steps: int = 50) -> None:
        super().__init__(
            dirpath=dirpath, save_top_k=0, save_last=True, every_n_train_steps=every_n_train_steps
        )

    def on_train_batch_end(
        self,
        trainer: pl.Trainer,
        pl_module: pl.LightningModule,
        outputs: Any,
        batch: Any,
        batch_idx: int,
    ) -> None:
        if batch_idx + 1 < trainer.num_training_batches:
            super().on_train_batch_end(trainer, pl_module, outputs, batch, batch_idx)

    def on_train_epoch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if not self._should_skip_saving_checkpoint(trainer):
            self._save_last_checkpoint(trainer, self._monitor_candidates(trainer))


class RunConfig(pl.Callback):
    """Stores the run's resolved config and the stage name in every checkpoint, so a checkpoint
    alone rebuilds its system (evaluation, flight, export) without the run directory."""

    def __init__(self, config: dict[str, Any], stage: str) -> None:
        self.config, self.stage = config, stage

    def on_save_checkpoint(
        self, trainer: pl.Trainer, pl_module: pl.LightningModule, checkpoint: dict[str, Any]
    ) -> None:
        checkpoint["mulvprl"] = {"config": self.config, "stage": self.stage}


class ValidationRecord(pl.Callback):
    """The stage's latest validation metrics (`val/...`), kept in its checkpoints, so that a stage
    resumed after its last validation still has them (what `optimized_metric` is read from)."""

    def __init__(self) -> None:
        self.metrics: dict[str, float] = {}

    def on_validation_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if not trainer.sanity_checking:
            metrics = trainer.callback_metrics
            self.metrics = {k: float(v) for k, v in metrics.items() if k.startswith("val/")}

    def state_dict(self) -> dict[str, Any]:
        return {"metrics": dict(self.metrics)}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.metrics = dict(state_dict["metrics"])
