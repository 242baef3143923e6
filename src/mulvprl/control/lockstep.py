"""Many flights (worlds × flight seeds) flown in lockstep: every step renders each active flight's
camera and makes one batched policy call for all of them; a finished flight drops out and its
stream takes the next waiting flight.

Each flight keeps its own rng (the same seed gives the same noise as the single `fly`), its own
controller and its own camera render, so with a reference pilot a flight is bit for bit the
single flight; a learned policy's batched inference differs from stepping it alone only in the
last bits (which the closed loop may amplify over a long flight).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from mulvprl.control.controller import Controller, ControllerParams
from mulvprl.control.flight import (
    ARRIVAL,
    ExpertReference,
    FlightLimits,
    FlightRecord,
    FlightRun,
    Pilot,
    StraightReference,
)
from mulvprl.control.streaming import BatchPolicy, Prediction
from mulvprl.errors import MulvprlError
from mulvprl.sim import Camera, World
from mulvprl.sim.dynamics import Pose

REFERENCES = ("expert", "straight")
# The generated rooms worlds lead somewhere: their centreline's end is a goal even when explored.
GOAL_KINDS = frozenset({"rooms"})


@dataclass(frozen=True)
class FlightSpec:
    """One flight of a suite: where, with which noise seed, and how it is scored."""

    world: World
    seed: int = 0
    scoring: str = ARRIVAL
    stop_at_end: bool = True  # as FlightRun: False for exploration worlds whose end is no goal
    kind: str = ""  # the world's kind, for per-kind statistics

    @property
    def name(self) -> str:
        return self.world.name


def suite_flights(suite: Sequence[Any], seeds: Sequence[int]) -> list[FlightSpec]:
    """The flights of a suite (`mulvprl.sim.flight_suite`'s SuiteWorlds: world, kind, scoring)
    for every flight seed, world by world."""
    if not seeds:
        raise MulvprlError("flight_seeds: expected at least one seed")
    return [
        FlightSpec(
            w.world,
            int(seed),
            w.scoring,
            w.scoring == ARRIVAL or w.kind in GOAL_KINDS,
            w.kind,
        )
        for w in suite
        for seed in seeds
    ]


class BatchPilot(Protocol):
    """What flies `streams` flights at once: one prediction per given frame (and pose)."""

    @property
    def streams(self) -> int: ...

    def reset(self, streams: Sequence[int]) -> None: ...

    def step(
        self, frames: Sequence[np.ndarray], poses: Sequence[Pose], streams: Sequence[int]
    ) -> list[Prediction]: ...


class CameraPilots:
    """A batched camera policy (`StreamingPolicy(streams=S)`, `CombinedPolicy`): frames only."""

    def __init__(self, policy: BatchPolicy) -> None:
        self.policy = policy

    @property
    def streams(self) -> int:
        return self.policy.streams

    def reset(self, streams: Sequence[int]) -> None:
        self.policy.reset(streams)

    def step(
        self, frames: Sequence[np.ndarray], poses: Sequence[Pose], streams: Sequence[int]
    ) -> list[Prediction]:
        return self.policy.step(frames, streams)


class PilotPerFlight:
    """One single-flight `Pilot` per flight (the references): flight i flies on stream i."""

    def __init__(self, pilots: Sequence[Pilot]) -> None:
        self.pilots = list(pilots)

    @property
    def streams(self) -> int:
        return len(self.pilots)

    def reset(self, streams: Sequence[int]) -> None:
        for s in streams:
            self.pilots[s].reset()

    def step(
        self, frames: Sequence[np.ndarray], poses: Sequence[Pose], streams: Sequence[int]
    ) -> list[Prediction]:
        return [
            self.pilots[s](frame, pose)
            for frame, pose, s in zip(frames, poses, streams, strict=True)
        ]


def reference_pilots(name: str, flights: Sequence[FlightSpec]) -> PilotPerFlight:
    """`expert` (each flight's world's expert) or `straight` for every flight."""
    if name == "expert":
        return PilotPerFlight([ExpertReference(f.world) for f in flights])
    if name == "straight":
        return PilotPerFlight([StraightReference() for _ in flights])
    raise MulvprlError(f"policy={name}: expected one of {', '.join(REFERENCES)}")


FlightDone = Callable[[int, FlightRecord], None]


def fly_suite(
    flights: Sequence[FlightSpec],
    pilot: BatchPilot,
    camera: Camera,
    controller: ControllerParams | None = None,
    limits: FlightLimits | None = None,
    noise: bool = True,
    on_done: FlightDone | None = None,
) -> list[FlightRecord]:
    """Fly every flight in lockstep; the records in the order of `flights`.

    With `pilot.streams` ≥ len(flights), flight i flies on stream i from the first step; with
    fewer, at most `streams` fly at once and a freed stream is reset for the next flight.
    `on_done(i, record)` is told of each flight as it ends (progress, logs).
    """
    if not flights:
        raise MulvprlError("flights: expected at least one flight")
    if pilot.streams < 1:
        raise MulvprlError(f"pilot.streams={pilot.streams}: expected at least 1")
    params = controller or ControllerParams()
    pending = deque(range(len(flights)))
    free = deque(range(pilot.streams))
    active: dict[int, tuple[int, FlightRun]] = {}  # stream: (flight index, its run)
    records: list[FlightRecord | None] = [None] * len(flights)
    while pending or active:
        started = []
        while pending and free:
            stream, index = free.popleft(), pending.popleft()
            spec = flights[index]
            run = FlightRun(
                spec.world,
                Controller(params),
                spec.seed,
                limits,
                noise,
                spec.scoring,
                spec.stop_at_end,
            )
            active[stream] = (index, run)
            started.append(stream)
        if started:
            pilot.reset(started)
        streams = sorted(active)
        runs = [active[s][1] for s in streams]
        frames = [run.render(camera) for run in runs]
        predictions = pilot.step(frames, [run.pose for run in runs], streams)
        for stream, run, prediction in zip(streams, runs, predictions, strict=True):
            run.advance(prediction)
            if run.done:
                index = active.pop(stream)[0]
                records[index] = run.record()
                free.append(stream)
                if on_done is not None:
                    on_done(index, records[index])
    return [r for r in records if r is not None]
