"""What flies: a trained system as a flying policy (frames prepared as its training data were, and
a collision policy of a second system for one without a collision head, as the paper flew them),
or a reference; one record for a single flight, a suite, footage and DAgger."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from torch import nn

from mulvprl.control.flight import ExpertReference, Pilot, PolicyPilot, StraightReference
from mulvprl.control.lockstep import (
    REFERENCES,
    BatchPilot,
    CameraPilots,
    FlightSpec,
    reference_pilots,
)
from mulvprl.control.streaming import CombinedPolicy, StreamingPolicy
from mulvprl.datamodules.preprocess import data_preprocess
from mulvprl.errors import MulvprlError
from mulvprl.sim import World


@dataclass(frozen=True)
class TrainedModel:
    """A trained module with what its run config says: the `data` node (width, height, crop,
    history, step), the system's name, and where it came from (named in messages)."""

    module: nn.Module
    data: Mapping[str, Any]
    system: str
    source: str


@dataclass(frozen=True)
class Window:
    """The frames a policy observes, [t−kn, …, t−n, t]: k = history, n = step (in frames)."""

    history: int
    step: int

    def describe(self, frame_period_s: float) -> dict[str, float | int]:
        """JSON-ready, in frames and in seconds at a camera that delivers a frame every
        `frame_period_s` (the flight's dt): n·dt between observed frames, k·n·dt end to end."""
        return {
            "history": self.history,
            "step": self.step,
            "frames": self.history + 1,
            "frame_period_s": frame_period_s,
            "frames_apart_s": round(self.step * frame_period_s, 9),
            "span_s": round(self.history * self.step * frame_period_s, 9),
        }


@dataclass
class FlyingPolicy:
    """A trained policy ready to stream (`policy`), or a reference (None), with what a flight's
    record says about it."""

    policy: StreamingPolicy | CombinedPolicy | None  # None: the reference named `system`
    system: str
    frame_size: tuple[int, int]  # width, height the training frames were rendered at
    streaming: bool
    window: Window | None = None  # the steering policy's
    coll_window: Window | None = None  # the collision policy's, with coll_ckpt
    coll_temperature: float = 1.0  # p_coll = sigmoid(logit / T) of the policy that sets the speed
    calibration: dict[str, Any] | None = None  # where T came from (for the flight record)
    training_seed: int | None = None  # the checkpoint's run config's seed (references: none)

    def pilot(self, world: World) -> Pilot:
        """What flies one camera through `world`."""
        if self.policy is not None:
            return PolicyPilot(self.policy)
        return ExpertReference(world) if self.system == "expert" else StraightReference()

    def batch_pilot(self, flights: Sequence[FlightSpec]) -> BatchPilot:
        """What flies `flights` in lockstep (the policy's streams, or a reference per flight)."""
        if self.policy is not None:
            return CameraPilots(self.policy)
        return reference_pilots(self.system, flights)


def reference_policy(name: str, frame_size: tuple[int, int]) -> FlyingPolicy:
    """A reference (expert: the simulator's steering label; straight: steering 0), flown at
    `frame_size`; neither predicts a collision."""
    if name not in REFERENCES:
        raise MulvprlError(f"policy={name}: expected one of {', '.join(REFERENCES)}")
    return FlyingPolicy(None, name, frame_size, False)


def policy_from_trained(
    module: nn.Module,
    data: Mapping[str, Any],
    warmup: str = "zeros",
    streaming: bool = True,
    streams: int = 1,
    coll_temperature: float = 1.0,
) -> StreamingPolicy:
    """The streaming policy of a trained system, from its run config's `data` node (frame size,
    crop, history, step), so it sees frames exactly as its training data were made;
    `coll_temperature` calibrates its collision head (sigmoid(logit / T))."""
    preprocess = data_preprocess(data)
    try:
        history, step = int(data["history"]), int(data["step"])
    except (KeyError, TypeError) as error:
        raise MulvprlError(f"run config data: missing or invalid key ({error})") from None
    return StreamingPolicy(
        module,
        preprocess.output_size,
        history=history,
        step=step,
        preprocess=preprocess,
        warmup=warmup,
        streaming=streaming,
        streams=streams,
        coll_temperature=coll_temperature,
    )


def flying_policy(
    model: TrainedModel,
    coll: TrainedModel | None = None,
    warmup: str = "zeros",
    streaming: bool = True,
    streams: int = 1,
    coll_temperature: float = 1.0,
) -> FlyingPolicy:
    """The policy that flies `model` on `streams` cameras; a system without a collision head needs
    `coll`, whose collision head then decides the speed. `coll_temperature` calibrates the
    collision head that decides it (`coll`'s when given)."""
    own_t = 1.0 if coll is not None else coll_temperature
    policy = policy_from_trained(model.module, model.data, warmup, streaming, streams, own_t)
    if not policy.has_steer:
        raise MulvprlError(
            f"{model.source}: system {model.system!r} has no steering head; fly a system that "
            "steers and pass this one as coll_ckpt=PATH"
        )
    combined: StreamingPolicy | CombinedPolicy = policy
    system = model.system
    if coll is not None:
        coll_policy = policy_from_trained(
            coll.module, coll.data, warmup, streaming, streams, coll_temperature
        )
        if not coll_policy.has_coll:
            raise MulvprlError(f"{coll.source}: this system has no collision head")
        combined = CombinedPolicy(policy, coll_policy)
        system = f"{system}+{coll.system}_coll"
    elif not policy.has_coll:
        raise MulvprlError(
            f"{model.source}: system {model.system!r} has no collision head; pass coll_ckpt=PATH "
            "of one that has (e.g. MulVPRL), as the paper flew its steering-only baselines"
        )
    size = (int(model.data["width"]), int(model.data["height"]))
    window = Window(policy.history, policy.step_size)
    coll_window = None if coll is None else Window(coll_policy.history, coll_policy.step_size)
    return FlyingPolicy(
        combined, system, size, policy.streaming, window, coll_window, coll_temperature
    )
