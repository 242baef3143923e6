"""The sealed test suite: its composition, its own stream, its disjointness from the development
suite (disjointness from every recording: tests/sim/test_suite.py), and the development alias."""

import random
from collections import Counter

import numpy as np
import pytest

from mulvprl.control import Controller, ExpertReference, FlightLimits, StraightReference, fly
from mulvprl.errors import MulvprlError
from mulvprl.sim import (
    ARRIVAL,
    EXPLORATION,
    NAMED_WORLDS,
    ROUTE,
    Camera,
    flight_suite,
    geometry_fingerprint,
    named_world,
    suite_manifest,
)
from mulvprl.sim import suite as suite_module
from mulvprl.sim.suite import SEALED, SEALED_ENTROPY, SUITE_ENTROPY, SUITES, suite_name

# suite_manifest(flight_suite(name))["hash"]: heldout's as tests/sim/test_suite.py and every
# earlier run folder record it (the sealed suite changed none of its worlds)
HELDOUT_HASH = "92cfa287af01056feb2f669658d42c4ad40833fad516b45a9cbee80acb056025"
SEALED_HASH = "8b91906924502a9766a05fc085e342531d8545ff865076ff3cc302e42cc94b9a"
CAMERA = Camera(width=16, height=12)  # the references ignore the frames


def _rebuilt(name: str):
    suite_module._generated.cache_clear()
    suite_module._suite.cache_clear()
    return flight_suite(name)


def _turning_deg(centreline: np.ndarray) -> float:
    """The largest change of heading along the centreline from its start (degrees)."""
    d = np.diff(centreline, axis=0)
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return float(np.degrees(np.max(np.abs(heading - heading[0]))))


def test_the_sealed_suite_is_sixty_generated_worlds_a_quarter_of_them_offices():
    suite = flight_suite(SEALED)
    kinds = Counter(w.kind for w in suite)
    assert len(suite) >= 60 and kinds == {ROUTE: 30, "rooms": 14, "office": 16}
    assert kinds["office"] >= len(suite) / 4
    # no named world: those are the recorded testing split's
    named = {geometry_fingerprint(named_world(n)) for n in NAMED_WORLDS}
    assert not named & {w.fingerprint for w in suite}
    assert all(w.name.startswith("sealed-") and w.name not in NAMED_WORLDS for w in suite)
    assert len({w.name for w in suite}) == len({w.fingerprint for w in suite}) == len(suite)
    assert {w.scoring for w in suite if w.kind == ROUTE} == {ARRIVAL}
    assert {w.scoring for w in suite if w.kind != ROUTE} == {EXPLORATION}
    # the routes are corridors with turns: all but one (a straight draw) turn 20° or more
    turns = [_turning_deg(w.world.centreline) for w in suite if w.kind == ROUTE]
    assert sum(t >= 20.0 for t in turns) >= 29 and sum(t >= 90.0 for t in turns) >= 10


def test_the_sealed_suite_is_fixed_and_drawn_from_its_own_stream():
    assert SEALED_ENTROPY != SUITE_ENTROPY and SEALED_ENTROPY.bit_length() == 128
    state, pystate = np.random.get_state(), random.getstate()  # noqa: NPY002
    assert suite_manifest(_rebuilt(SEALED))["hash"] == SEALED_HASH
    after = np.random.get_state()  # noqa: NPY002
    assert state[0] == after[0] and np.array_equal(state[1], after[1]) and state[2:] == after[2:]
    assert random.getstate() == pystate
    assert flight_suite(SEALED) is flight_suite(SEALED)


def test_heldout_is_unchanged_and_shares_no_world_with_the_sealed_suite():
    heldout = _rebuilt("heldout")
    assert suite_manifest(heldout)["hash"] == HELDOUT_HASH
    assert not {w.fingerprint for w in heldout} & {w.fingerprint for w in flight_suite(SEALED)}
    assert not {w.name for w in heldout} & {w.name for w in flight_suite(SEALED)}


def test_development_is_the_heldout_suite_by_another_name():
    assert {"heldout", "development", SEALED} <= set(SUITES) and "test" not in SUITES
    assert suite_name("development") == suite_name("heldout") == "heldout"
    assert flight_suite("development") is flight_suite("heldout")
    assert suite_manifest(flight_suite("development"))["hash"] == HELDOUT_HASH
    with pytest.raises(MulvprlError, match=r"suite='test'.*development.*"):
        flight_suite("test")


def _fly(world, pilot, **kw):
    return fly(world, pilot, Controller(), CAMERA, seed=0, limits=FlightLimits(), **kw)


@pytest.mark.slow
def test_the_references_bound_the_sealed_suite():
    # seed 0, FlightLimits(): the expert reaches the end of every route, straight of none; the
    # expert explores every exploration world but sealed-office07 (it collides circling the end)
    suite = flight_suite(SEALED)
    routes = [w.world for w in suite if w.kind == ROUTE]
    assert all(_fly(w, StraightReference()).outcome == "collision" for w in routes)
    for world in routes:
        assert _fly(world, ExpertReference(world)).outcome == "reached_end", world.name
    explored = {
        w.name: _fly(
            w.world, ExpertReference(w.world), scoring=EXPLORATION, stop_at_end=False
        ).outcome
        for w in suite
        if w.scoring == EXPLORATION
    }
    assert [n for n, o in explored.items() if o != "explored"] == ["sealed-office07"]
