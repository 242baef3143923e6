"""The Lightning layer: the training stages of every system, and the callbacks they rely on."""

from mulvprl.lightning_modules.base import PolicyStage, StageModule
from mulvprl.lightning_modules.callbacks import (
    AtomicCheckpointIO,
    BestCheckpoint,
    LastCheckpoint,
    ResumeState,
    RunConfig,
    ValidationRecord,
)
from mulvprl.lightning_modules.contrastive import ContrastiveStage
from mulvprl.lightning_modules.imitation import ImitationStage
from mulvprl.lightning_modules.supervised import SupervisedStage
from mulvprl.lightning_modules.views import TwoViewStage

__all__ = [
    "AtomicCheckpointIO",
    "BestCheckpoint",
    "ContrastiveStage",
    "ImitationStage",
    "LastCheckpoint",
    "PolicyStage",
    "ResumeState",
    "RunConfig",
    "StageModule",
    "SupervisedStage",
    "TwoViewStage",
    "ValidationRecord",
]
