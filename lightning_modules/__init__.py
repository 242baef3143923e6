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
from mulvprl.lightning_modules.imitation import ImitationStage
from mulvprl.lightning_modules.prospective import ProspectiveStage
from mulvprl.lightning_modules.supervised import SupervisedStage
from mulvprl.lightning_modules.views import TwoViewStage

# The name before ProspectiveStage: run configs and checkpoints written before the rename give it
# as their stage-I module's _target_.
ContrastiveStage = ProspectiveStage

__all__ = [
    "AtomicCheckpointIO",
    "BestCheckpoint",
    "ContrastiveStage",
    "ImitationStage",
    "LastCheckpoint",
    "PolicyStage",
    "ProspectiveStage",
    "ResumeState",
    "RunConfig",
    "StageModule",
    "SupervisedStage",
    "TwoViewStage",
    "ValidationRecord",
]
