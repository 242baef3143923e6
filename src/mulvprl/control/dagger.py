"""DAgger's flights: the current policy flown closed-loop through the training worlds, from each
world's start and from random points along its centreline, keeping the states it visits
(`mulvprl.sim.dagger` labels them with the expert and writes them as training experiments)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mulvprl.control.controller import ControllerParams
from mulvprl.control.flight import FlightLimits
from mulvprl.control.lockstep import CameraPilots, FlightSpec, fly_suite
from mulvprl.control.streaming import BatchPolicy
from mulvprl.errors import MulvprlError
from mulvprl.sim import Camera, Pose, World
from mulvprl.sim.dagger import VisitedStates


@dataclass(frozen=True)
class DaggerFlights:
    """How much a DAgger round flies: `flights_per_world` flights per world (the first from the
    world's start, the others from random centreline points), each ending after `time_limit_s`,
    at a collision, at the goal zone, or trapped (`trap_time_s` without progress; short, so a
    policy halted in front of a wall adds a few seconds of the same view, not minutes)."""

    flights_per_world: int = 1
    time_limit_s: float = 60.0
    trap_time_s: float = 10.0

    def __post_init__(self) -> None:
        if self.flights_per_world < 1:
            raise MulvprlError(
                f"dagger.flights_per_world={self.flights_per_world}: expected at least 1"
            )
        if self.time_limit_s <= 0 or self.trap_time_s <= 0:
            raise MulvprlError(
                f"dagger.time_limit_s={self.time_limit_s}, trap_time_s={self.trap_time_s}: "
                "expected > 0"
            )


def flight_starts(world: World, count: int, rng: np.random.Generator) -> list[World]:
    """`world` and `count - 1` copies starting on the centreline at s ~ U(0, 0.85 L), facing
    along it (the geometry is shared; only `start` differs)."""
    worlds = [world]
    for s in rng.uniform(0.0, 0.85 * world.length, count - 1):
        x, y = world.point_at(float(s))
        start = Pose(float(x), float(y), float(world.heading_at(float(s))))
        worlds.append(dataclasses.replace(world, start=start))
    return worlds


def fly_visits(
    policy: BatchPolicy,
    worlds: Sequence[World],
    camera: Camera,
    flights: DaggerFlights | None = None,
    *,
    controller: ControllerParams | None = None,
    seed: int | Sequence[int] = 0,
) -> list[VisitedStates]:
    """Fly `policy` (`policy.streams` flights at once, in lockstep) and return, flight by flight,
    the poses it acted from (one per camera frame) with the speed at each; deterministic for a
    given `seed` (start points, sensor and process noise)."""
    flights = flights or DaggerFlights()
    if not worlds:
        raise MulvprlError("dagger.worlds: expected at least one world to fly")
    start_seq, noise_seq = np.random.SeedSequence(seed).spawn(2)
    rng = np.random.default_rng(start_seq)
    starts = [s for w in worlds for s in flight_starts(w, flights.flights_per_world, rng)]
    noise = noise_seq.generate_state(len(starts), np.uint32)
    specs = [FlightSpec(start, int(n)) for start, n in zip(starts, noise, strict=True)]
    limits = FlightLimits(max_time_s=flights.time_limit_s, trap_time_s=flights.trap_time_s)
    records = fly_suite(specs, CameraPilots(policy), camera, controller, limits)
    visits = []
    for spec, record in zip(specs, records, strict=True):
        speeds = np.concatenate([[0.0], record.steps["speed_mps"][:-1]])
        visits.append(VisitedStates(spec.world, record.poses[:-1], speeds, record.outcome))
    return visits
