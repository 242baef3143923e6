"""The one builder of what flies: a checkpoint's policy (with another's collision head and its
calibration) or a reference, chosen as mulvprl-fly's `policy` / `ckpt` keys choose it.

Not exported by `mulvprl.control`: it loads checkpoints, and `mulvprl.checkpoints` imports
`mulvprl.control`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mulvprl.checkpoints import load_policy
from mulvprl.control.lockstep import REFERENCES
from mulvprl.control.policies import FlyingPolicy, reference_policy
from mulvprl.errors import MulvprlError

POLICIES = ("model", *REFERENCES)


@dataclass(frozen=True)
class PilotChoice:
    """`policy` model flies `ckpt` (a system without a collision head with `coll_ckpt`'s, p_coll
    calibrated as `calibration` says: none | auto | PATH); expert and straight are references,
    flown at `reference_size` (W, H). `warmup` and `streaming` as `StreamingPolicy` takes them."""

    policy: str
    ckpt: str | None
    coll_ckpt: str | None
    calibration: str | None
    warmup: str
    streaming: bool
    reference_size: tuple[int, int]

    @classmethod
    def from_mapping(cls, cfg: Mapping[str, Any]) -> PilotChoice:
        """From mulvprl-fly's config keys (conf/fly.yaml)."""
        reference = cfg["reference_data"]
        return cls(
            policy=str(cfg["policy"]),
            ckpt=cfg["ckpt"],
            coll_ckpt=cfg["coll_ckpt"],
            calibration=cfg["calibration"],
            warmup=cfg["warmup"],
            streaming=cfg["streaming"],
            reference_size=(int(reference["width"]), int(reference["height"])),
        )


def load_pilot(choice: PilotChoice, streams: int = 1) -> FlyingPolicy:
    """What `choice` flies, on `streams` cameras at once."""
    if choice.policy not in POLICIES:
        raise MulvprlError(f"policy={choice.policy}: expected one of {', '.join(POLICIES)}")
    if choice.policy in REFERENCES:
        return reference_policy(choice.policy, choice.reference_size)
    if not choice.ckpt:
        raise MulvprlError("ckpt: required with policy=model (or use policy=expert|straight)")
    if streams < 1:
        raise MulvprlError(f"streams={streams}: expected null (all flights) or >= 1")
    return load_policy(
        choice.ckpt, choice.coll_ckpt, choice.warmup, choice.streaming, streams, choice.calibration
    )
