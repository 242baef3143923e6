"""Closed-loop validation: fly the model being trained through a few worlds after every validation
epoch, so that the checkpoint kept can be the one that flies furthest, not the one with the lowest
validation loss (the two disagree: a low loss on the recorded frames does not make a policy that
recovers from its own mistakes)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import lightning.pytorch as pl
import numpy as np
import torch
from torch import nn

from mulvprl.control import ControllerParams, FlightLimits, FlightRecord, policy_from_trained
from mulvprl.control.lockstep import CameraPilots, FlightSpec, fly_suite
from mulvprl.errors import MulvprlError
from mulvprl.sim import BASE_NOISE_STD, Camera, World

SUCCESS, PROGRESS = "val/flight_success", "val/flight_progress"
GOAL_ZONE_M = FlightLimits().goal_zone_m  # scored as mulvprl-fly scores an arrival


@dataclass(frozen=True)
class FlightScores:
    """Share of flights that reached the goal zone, mean fraction of the centreline flown, and
    the flights themselves."""

    success: float
    progress: float
    flights: tuple[FlightRecord, ...] = field(default=(), repr=False)


def score_flights(
    flights: Sequence[FlightRecord], goal_zone_m: float = GOAL_ZONE_M
) -> FlightScores:
    """A flight succeeds when it came within `goal_zone_m` of the centreline's end; its progress
    is the furthest point along the centreline over the centreline's length, at most 1."""
    if not flights:
        raise MulvprlError("flight validation: no flights to score (expected at least one world)")
    progress = np.array([f.progress_m for f in flights])
    length = np.array([f.world_length_m for f in flights])
    reached = progress >= length - goal_zone_m
    fraction = np.clip(progress / np.maximum(length, 1e-9), 0.0, 1.0)
    return FlightScores(float(reached.mean()), float(fraction.mean()), tuple(flights))


def fly_module(
    module: nn.Module,
    data: Mapping[str, Any],
    worlds: Sequence[World],
    time_limit_s: float,
    controller: ControllerParams | None = None,
    seed: int = 0,
    goal_zone_m: float = GOAL_ZONE_M,
) -> FlightScores:
    """Fly `module` (a trained stage, CPU) once through each world from its start, all worlds in
    lockstep (one batched policy call per step), with the recorder's camera at the data's frame
    size and sensor noise drawn from `seed + i` for world i."""
    policy = policy_from_trained(module, data, streams=len(worlds))
    camera = Camera(width=int(data["width"]), height=int(data["height"]), noise_std=BASE_NOISE_STD)
    limits = FlightLimits(max_time_s=time_limit_s, goal_zone_m=goal_zone_m)
    flights = [FlightSpec(world, seed + i) for i, world in enumerate(worlds)]
    records = fly_suite(flights, CameraPilots(policy), camera, controller, limits)
    return score_flights(records, goal_zone_m)


class FlightValidation(pl.Callback):
    """After every validation epoch (not the sanity check), fly the live module in eval mode and
    log `val/flight_success` and `val/flight_progress`; every module's train/eval mode, the
    module's device and the global RNG states are left as they were, so training (and its exact
    resume) is unchanged. Add it to the final stage only: earlier stages have no policy."""

    def __init__(
        self,
        worlds: Sequence[World],
        data: Mapping[str, Any],
        time_limit_s: float = 300.0,
        controller: ControllerParams | None = None,
        seed: int = 0,
        goal_zone_m: float = GOAL_ZONE_M,
    ) -> None:
        if not worlds:
            raise MulvprlError("flight_validation.worlds: expected at least one world")
        if time_limit_s <= 0:
            raise MulvprlError(f"flight_validation.time_limit_s={time_limit_s}: expected > 0")
        self.worlds = tuple(worlds)
        self.data = dict(data)
        self.time_limit_s = float(time_limit_s)
        self.controller = controller or ControllerParams()
        self.seed = seed
        self.goal_zone_m = goal_zone_m
        self.last: FlightScores | None = None

    def on_validation_epoch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if trainer.sanity_checking:
            return
        self.last = self.fly(pl_module)
        # sync_dist: every process flies the same weights; the mean keeps Lightning from warning.
        pl_module.log(SUCCESS, self.last.success, sync_dist=True)
        pl_module.log(PROGRESS, self.last.progress, sync_dist=True)

    def fly(self, module: nn.Module) -> FlightScores:
        modes = [(m, m.training) for m in module.modules()]
        device = next(module.parameters()).device
        rng = torch.get_rng_state()
        try:
            # The policy streams on the CPU; `.to` swaps the parameters' data in place, so the
            # optimiser's references stay valid (outside the validation loop's inference mode,
            # or the parameters would come back as inference tensors).
            if device.type != "cpu":
                with torch.inference_mode(False):
                    module.cpu()
            with torch.inference_mode():
                return fly_module(
                    module,
                    self.data,
                    self.worlds,
                    self.time_limit_s,
                    self.controller,
                    self.seed,
                    self.goal_zone_m,
                )
        finally:
            if device.type != "cpu":
                with torch.inference_mode(False):
                    module.to(device)
            for m, training in modes:
                m.training = training
            torch.set_rng_state(rng)
