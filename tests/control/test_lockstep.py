"""Flights flown in lockstep are the single flights: bit for bit with the references, and within
1e-5 per step with a learned policy (batched inference differs in the last bits)."""

from __future__ import annotations

import numpy as np
import pytest
from tiny_systems import SIZE, mulvprl_stage

from mulvprl.control import (
    EXPLORATION,
    Controller,
    ControllerParams,
    ExpertReference,
    FlightLimits,
    PolicyPilot,
    StraightReference,
    StreamingPolicy,
    fly,
)
from mulvprl.control.lockstep import (
    CameraPilots,
    FlightSpec,
    PilotPerFlight,
    fly_suite,
    reference_pilots,
)
from mulvprl.errors import MulvprlError
from mulvprl.sim import Camera, generate_world, named_world

FAST = ControllerParams(v_max=0.5)
LIMITS = FlightLimits(max_time_s=100.0, exploration_time_s=15.0)
CAMERA = Camera(32, 24, noise_std=2.0)  # the tiny systems' frame size (W, H)


def mixed_flights() -> list[FlightSpec]:
    rooms = generate_world(np.random.default_rng(5), "rooms", name="rooms-test")
    return [
        FlightSpec(named_world("corridor2"), 0),
        FlightSpec(named_world("corridor2"), 1),
        FlightSpec(named_world("corridor1"), 3),
        FlightSpec(named_world("office"), 0, EXPLORATION, stop_at_end=False, kind="office"),
        FlightSpec(named_world("deadend"), 2, EXPLORATION, stop_at_end=False, kind="deadend"),
        FlightSpec(rooms, 0, EXPLORATION, kind="rooms"),
    ]


def single(spec: FlightSpec, pilot, camera: Camera = CAMERA, limits: FlightLimits = LIMITS):
    return fly(
        spec.world,
        pilot,
        Controller(FAST),
        camera,
        spec.seed,
        limits,
        scoring=spec.scoring,
        stop_at_end=spec.stop_at_end,
    )


class Recording:
    """A batch pilot that records which streams each step saw."""

    def __init__(self, inner) -> None:
        self.inner, self.calls = inner, []

    @property
    def streams(self) -> int:
        return self.inner.streams

    def reset(self, streams) -> None:
        self.inner.reset(streams)

    def step(self, frames, poses, streams):
        self.calls.append(list(streams))
        return self.inner.step(frames, poses, streams)


@pytest.mark.parametrize("reference", ["expert", "straight"])
def test_references_in_lockstep_are_the_single_flights_bit_for_bit(reference: str) -> None:
    flights = mixed_flights()
    pilot = Recording(reference_pilots(reference, flights))
    done = []
    records = fly_suite(
        flights, pilot, CAMERA, FAST, LIMITS, on_done=lambda i, r: done.append((i, len(r.poses)))
    )
    assert len(pilot.calls) == max(len(r.poses) - 1 for r in records)  # one call per step
    for spec, record in zip(flights, records, strict=True):
        alone = single(
            spec, ExpertReference(spec.world) if reference == "expert" else StraightReference()
        )
        assert record.outcome == alone.outcome
        assert record.world == spec.name and record.seed == spec.seed
        assert np.array_equal(record.poses, alone.poses)
        for key, values in alone.steps.items():
            assert np.array_equal(record.steps[key], values), key
        assert record.summary() == alone.summary()
    # finished flights drop out: stream i (flight i) is stepped exactly its flight's steps
    for i, record in enumerate(records):
        assert sum(i in call for call in pilot.calls) == len(record.poses) - 1
    assert [i for i, _ in done] == sorted(range(len(flights)), key=lambda i: len(records[i].poses))
    if reference == "expert":
        assert {r.outcome for r in records} >= {"reached_end", "explored"}
    else:
        assert "collision" in {r.outcome for r in records}


def test_a_learned_policy_in_lockstep_predicts_as_it_does_alone() -> None:
    module = mulvprl_stage()
    flights = mixed_flights()[:4]
    limits = FlightLimits(max_time_s=2.0, exploration_time_s=2.0)  # the first 20 steps
    batched = StreamingPolicy(module, SIZE, history=3, step=2, streams=2)  # fewer than flights
    pilot = Recording(CameraPilots(batched))
    records = fly_suite(flights, pilot, CAMERA, FAST, limits)
    assert max(len(call) for call in pilot.calls) == 2 and len(pilot.calls) == 40
    for spec, record in zip(flights, records, strict=True):
        alone = single(spec, PolicyPilot(StreamingPolicy(module, SIZE, 3, 2)), limits=limits)
        assert len(record.poses) == len(alone.poses) == 21
        for key in ("steer", "coll_prob"):
            np.testing.assert_allclose(record.steps[key], alone.steps[key], rtol=0, atol=1e-5)
        assert np.abs(record.poses - alone.poses).max() < 1e-5
    steer = np.concatenate([r.steps["steer"] for r in records])
    assert np.ptp(steer) > 1e-3  # the frames differ, so do the predictions


def test_bad_runs_are_one_line_errors() -> None:
    with pytest.raises(MulvprlError, match="flights: expected at least one"):
        fly_suite([], PilotPerFlight([]), CAMERA)
    with pytest.raises(MulvprlError, match="policy=hover"):
        reference_pilots("hover", mixed_flights())
