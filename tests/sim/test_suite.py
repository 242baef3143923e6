"""The development flight suite (heldout): its composition, its independence (and the sealed
suite's) from every recorded dataset, and that its route worlds need steering yet are flyable."""

import dataclasses
import hashlib
import json
import random
from pathlib import Path

import numpy as np
import pytest

from mulvprl.control import (
    Controller,
    ExpertReference,
    FlightLimits,
    StraightReference,
    fly,
)
from mulvprl.errors import MulvprlError
from mulvprl.sim import (
    ARRIVAL,
    EXPLORATION,
    NAMED_WORLDS,
    ROUTE,
    SUITES,
    Camera,
    Lighting,
    dataset_fingerprints,
    dataset_worlds,
    flight_suite,
    generate_world,
    geometry_fingerprint,
    record_dataset,
    suite_manifest,
)
from mulvprl.sim import suite as suite_module

# suite_manifest(flight_suite("heldout"))["hash"]; changes only when a world's geometry does
HELDOUT_HASH = "92cfa287af01056feb2f669658d42c4ad40833fad516b45a9cbee80acb056025"

# The worlds of record_dataset(scale="small", seed=0), computed before the suite existed: adding
# the suite (and the route generator) must leave every recorded dataset as it was.
SMALL_SEED0 = {
    "training": {
        "training00-rooms": "c110dc5101d8077537a0e0c9c8af4dc6b3151a79512b73e302ee8b99af3748b4",
        "training01-corridor": "783ea50131a1ec1233a1a51ca67774ad8828e6107f623fc596295d76d1030afa",
        "training02-office": "60721eeda16478f1cf5516d3e85d62e5932c4e0eb415104144087f74f40c198a",
        "training03-rooms": "618a3396e84d439f80981190d788f85daa36d335c1d7d39679167209797b3dda",
        "training04-office": "30deeff7b03425abea0f0b83cc4b6bbbc6c525c7d73e0046e81741fbb3ba5e4c",
        "training05-corridor": "37c879c62166b334b562a9694d251f64f0edc63dcb1a6c1700364db5f99aaac3",
        "training06-rooms": "8edb00f095879efc452114cda93ca2c9e611d1b83a96708c6b3f0b880e4f9572",
        "training07-corridor": "46be5d0cbcc519075116f40f5691bebdc16c53d143d77e94cdf8df3e9afd415c",
        "training08-rooms": "e8dbfea2177c3ec2a9df5b8af148c06d9e2154c5cbb5a675463fb18d83c8580e",
        "training09-office": "44fef651a99ef38181719713f989c1f8c6f9af0db5dcf07c3eeaca4d1d56c323",
    },
    "validation": {
        "validation00-corridor": "f58516faa008d97c92aad5c918e2dd493eb8ca83545145a07026267e2c3799b0",
        "validation01-office": "d3e640561048528c90d221a8ae81a9df00556dc17aa3094d44079cc7239415d6",
        "validation02-corridor": "94d14228e4fef301f16ab604742d9592eab9135c23edc17f557e60bd8ec6fb4a",
    },
    "testing": {
        "corridor1": "cd20d048d58e5766160949c1e3d69b44cecb148b82b597ec830b389cfd9025e8",
        "corridor2": "8cb3ba2c934f313a76f41cd5ea8daa77da850b6b621e62f0c65b2515ddc0184a",
        "deadend": "5ddc3b09cb62ee6ed6e21f136ceeda06392d5a453a2d96dedd70a7fbfde97e73",
        "office": "ac30641778edb47fe84c1562451179dcd61759b062321730657e2281d03887a6",
    },
}
CAMERA = Camera(width=16, height=12)  # the references ignore the frames


def _rebuilt(name: str = "heldout"):
    """The suite built afresh, not from the caches."""
    suite_module._generated.cache_clear()
    suite_module._suite.cache_clear()
    return flight_suite(name)


def test_the_heldout_suite_covers_every_generated_kind_and_the_named_worlds():
    suite = flight_suite()
    kinds = [w.kind for w in suite]
    assert kinds.count(ROUTE) == 14 and kinds.count("rooms") == 6
    assert sum(w.kind == "office" and w.name != "office" for w in suite) == 4
    assert [w.name for w in suite[-4:]] == list(NAMED_WORLDS)
    scoring = {w.name: w.scoring for w in suite}
    assert {n for n, s in scoring.items() if s == ARRIVAL} == {
        w.name for w in suite if w.kind == ROUTE
    } | {"corridor1", "corridor2"}
    assert {scoring[w.name] for w in suite if w.kind in ("rooms", "office")} == {EXPLORATION}
    assert scoring["deadend"] == EXPLORATION
    assert len({w.name for w in suite}) == len({w.fingerprint for w in suite}) == len(suite)
    for w in suite:
        assert w.fingerprint == geometry_fingerprint(w.world)


def test_the_suite_is_fixed_and_the_small_one_is_part_of_it():
    assert flight_suite() is flight_suite("heldout")
    assert suite_manifest(_rebuilt())["hash"] == HELDOUT_HASH
    assert set(SUITES) >= {"heldout", "heldout_small"}
    big = {w.name: w for w in flight_suite()}
    small = flight_suite("heldout_small")
    assert {w.kind for w in small} == {ROUTE, "rooms", "office", "corridor"}
    assert all(big[w.name].world is w.world for w in small)
    with pytest.raises(MulvprlError, match=r"suite='heldin'.*heldout"):
        flight_suite("heldin")


def test_the_manifest_is_json_and_its_hash_follows_the_geometry():
    suite = flight_suite("heldout_small")
    manifest = json.loads(json.dumps(suite_manifest(suite)))
    assert [w["name"] for w in manifest["worlds"]] == [w.name for w in suite]
    first = manifest["worlds"][0]
    assert set(first) == {"name", "kind", "scoring", "length_m", "fingerprint"}
    assert first["length_m"] == pytest.approx(suite[0].world.length, abs=1e-3)
    assert suite_manifest(suite[1:])["hash"] != manifest["hash"]
    assert suite_manifest(suite)["hash"] == manifest["hash"]


def test_the_fingerprint_is_geometry_to_the_millimetre():
    world = flight_suite("heldout_small")[0].world
    moved = generate_world(np.random.default_rng(0), ROUTE)
    assert geometry_fingerprint(world) != geometry_fingerprint(moved)
    renamed = dataclasses.replace(world, name="other", lighting=Lighting(gain=0.5))
    assert geometry_fingerprint(renamed) == geometry_fingerprint(world)
    shifted = dataclasses.replace(world, segments=world.segments + 2e-3)
    assert geometry_fingerprint(shifted) != geometry_fingerprint(world)


def _wall_points(world, step: float = 0.1) -> np.ndarray:
    seg = world.segments
    n = np.maximum(1, np.ceil(world.seg_len / step)).astype(int)
    return np.concatenate([np.linspace(s[:2], s[2:], k + 1) for s, k in zip(seg, n, strict=True)])


def _farthest_wall(world) -> float:
    """Metres from the centreline to the wall point farthest from it: at most a corridor's
    half-width (≤ 1.5 m) or an end wall's corner (≤ 1.8 m) without stubs or rooms."""
    return float(
        np.max(
            np.min(
                np.linalg.norm(_wall_points(world)[:, None] - world.centreline[None], axis=-1),
                axis=1,
            )
        )
    )


def test_route_worlds_have_no_junctions_stubs_or_rooms():
    routes = [w.world for w in flight_suite() if w.kind == ROUTE]
    assert all(_farthest_wall(w) < 1.85 for w in routes)
    # the same measure sees the side stubs and rooms of the recorder's corridors
    others = [
        generate_world(np.random.default_rng(s), k) for s in range(4) for k in ("corridor", "rooms")
    ]
    assert sum(_farthest_wall(w) > 1.85 for w in others) >= 6


def test_building_the_suite_changes_no_recorded_dataset():
    state, pystate = np.random.get_state(), random.getstate()  # noqa: NPY002
    _rebuilt()
    after = np.random.get_state()  # noqa: NPY002
    assert state[0] == after[0] and np.array_equal(state[1], after[1]) and state[2:] == after[2:]
    assert random.getstate() == pystate
    assert dataset_fingerprints("small", 0) == SMALL_SEED0


def _digest(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def test_a_tiny_recording_is_the_same_before_and_after_the_suite(tmp_path):
    kw = {"scale": "tiny", "width": 32, "height": 24, "progress": False}
    summary = record_dataset(tmp_path / "before", **kw)
    _rebuilt()
    record_dataset(tmp_path / "after", **kw)
    assert _digest(tmp_path / "before") == _digest(tmp_path / "after")
    # dataset_worlds names the worlds the recording flew
    for split, worlds in dataset_worlds("tiny", 0).items():
        assert tuple(sorted(w.name for w in worlds)) == summary.splits[split].worlds


def _check_disjoint(scales: tuple[str, ...], seeds: range) -> None:
    suite = flight_suite()
    generated = {w.fingerprint for w in suite if w.name not in NAMED_WORLDS}
    named = {w.fingerprint for w in suite if w.name in NAMED_WORLDS}
    sealed = {w.fingerprint for w in flight_suite("sealed")}
    assert len(generated) == 24 and len(named) == 4 and len(sealed) == 60
    assert not sealed & (generated | named)
    for scale in scales:
        for seed in seeds:
            splits = {s: set(f.values()) for s, f in dataset_fingerprints(scale, seed).items()}
            assert not (splits["training"] | splits["validation"]) & (generated | named)
            assert splits["testing"] == named, (scale, seed)
            # the sealed suite is in no split at all: not even the recorded testing one
            assert not set().union(*splits.values()) & sealed, (scale, seed)


def test_no_small_dataset_contains_a_suite_world():
    _check_disjoint(("tiny", "small"), range(21))


@pytest.mark.slow
def test_no_paper_dataset_contains_a_suite_world():
    _check_disjoint(("paper",), range(21))


def _fly(world, pilot, **kw):
    return fly(world, pilot, Controller(), CAMERA, seed=0, limits=FlightLimits(), **kw)


@pytest.mark.parametrize("name", [pytest.param("heldout", marks=pytest.mark.slow), "heldout_small"])
def test_route_worlds_need_steering_and_the_expert_flies_them_to_the_end(name):
    routes = [w.world for w in flight_suite(name) if w.kind == ROUTE]
    straight = [_fly(w, StraightReference()).outcome for w in routes]
    assert np.mean([o in ("collision", "trapped") for o in straight]) >= 0.8
    for world in routes:
        assert _fly(world, ExpertReference(world)).outcome == "reached_end", world.name


@pytest.mark.parametrize("name", [pytest.param("heldout", marks=pytest.mark.slow), "heldout_small"])
def test_the_expert_explores_for_two_minutes_without_a_collision(name):
    # past the end of the centreline (stop_at_end=False) the expert circles its last point
    for w in flight_suite(name):
        if w.scoring == EXPLORATION:
            flight = _fly(w.world, ExpertReference(w.world), scoring=EXPLORATION, stop_at_end=False)
            assert flight.time_s == pytest.approx(120.0) and flight.outcome == "explored", w.name
