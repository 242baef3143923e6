"""The flight suites: procedural worlds no recorded dataset contains, and the named ones.

`heldout` (alias `development`) is the development suite that levers are chosen on; `sealed` is
the sealed test suite, flown once per final decision and recorded in its ledger
(`mulvprl.ledger`). Every procedural world is drawn from its own child of a fixed 128-bit entropy
per suite stream (SUITE_ENTROPY, SEALED_ENTROPY), streams the recorder never uses (it seeds
`SeedSequence(seed)` with small integers), and each world is known by a fingerprint of its
geometry, so disjointness from any dataset is a set check (`dataset_fingerprints`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import cache

import numpy as np

from mulvprl.errors import MulvprlError
from mulvprl.sim.recorder import dataset_worlds
from mulvprl.sim.world import World
from mulvprl.sim.worlds import ROUTE, generate_world, named_world

ARRIVAL, EXPLORATION = "arrival", "exploration"
SUITE_ENTROPY = 0xF4485AFBDF8BF70514FCB84A78AA8C6D  # the development suite's worlds
SEALED_ENTROPY = 0x83667794312C02093FFB823E99E3166D  # the sealed suite's: secrets.randbits(128)
SEALED = "sealed"  # flown once per final decision, each flight a line of the ledger
_STREAMS = {"heldout": (SUITE_ENTROPY, ""), SEALED: (SEALED_ENTROPY, "sealed-")}  # entropy, prefix
_GENERATED = (ROUTE, "rooms", "office")  # the index is the first spawn key of a world's stream
_NAMED = {  # name: (kind, scoring)
    "corridor1": ("corridor", ARRIVAL),
    "corridor2": ("corridor", ARRIVAL),
    "deadend": ("deadend", EXPLORATION),
    "office": ("office", EXPLORATION),
}
_SCORING = {ROUTE: ARRIVAL, "rooms": EXPLORATION, "office": EXPLORATION}
_CONTENTS: dict[str, tuple[tuple[str, int] | str, ...]] = {  # (kind, index) or a named world
    "heldout": (
        *(("heldout", ROUTE, i) for i in range(14)),
        *(("heldout", "rooms", i) for i in range(6)),
        *(("heldout", "office", i) for i in range(4)),
        *_NAMED,
    ),
    "heldout_small": (
        ("heldout", ROUTE, 0),
        ("heldout", ROUTE, 1),
        ("heldout", "rooms", 0),
        ("heldout", "office", 0),
        "corridor1",
    ),
    # no named world: they are the recorded testing split's
    SEALED: (
        *((SEALED, ROUTE, i) for i in range(30)),
        *((SEALED, "rooms", i) for i in range(14)),
        *((SEALED, "office", i) for i in range(16)),
    ),
}
# another name for a suite: the same worlds, manifest, run data and scores as the suite's own
ALIASES = {"development": "heldout"}
SUITES: tuple[str, ...] = (*_CONTENTS, *ALIASES)


@dataclass(frozen=True)
class SuiteWorld:
    """A world of the suite, how it is scored, and the fingerprint that identifies it."""

    world: World
    kind: str  # "route", "rooms", "office" (generated); "corridor", "deadend", "office" (named)
    scoring: str  # ARRIVAL: fly to the end; EXPLORATION: fly for a time limit
    fingerprint: str

    @property
    def name(self) -> str:
        return self.world.name


def geometry_fingerprint(world: World) -> str:
    """sha256 (hex) of the wall segments and the centreline in whole millimetres.

    Geometry only (textures, lighting and the name do not count), rounded so that the last bits
    of floating point on another machine do not change it.
    """
    h = hashlib.sha256()
    for array in (world.segments, world.centreline):
        mm = np.round(np.asarray(array, dtype=np.float64) * 1000.0).astype("<i8")
        h.update(np.asarray(mm.shape, dtype="<i8").tobytes())
        h.update(mm.tobytes())
    return h.hexdigest()


@cache
def _generated(stream: str, kind: str, index: int) -> SuiteWorld:
    entropy, prefix = _STREAMS[stream]
    seq = np.random.SeedSequence(entropy, spawn_key=(_GENERATED.index(kind), index))
    world = generate_world(np.random.default_rng(seq), kind, name=f"{prefix}{kind}{index:02d}")
    return SuiteWorld(world, kind, _SCORING[kind], geometry_fingerprint(world))


@cache
def _named(name: str) -> SuiteWorld:
    world = named_world(name)
    kind, scoring = _NAMED[name]
    return SuiteWorld(world, kind, scoring, geometry_fingerprint(world))


def suite_name(name: str) -> str:
    """The suite that `name` flies: itself, or the suite it is an alias of (development:
    heldout), the name that manifests, metrics and mulvprl-compare know it by."""
    if name not in SUITES:
        raise MulvprlError(f"suite={name!r}: expected one of {', '.join(SUITES)}")
    return ALIASES.get(name, name)


def flight_suite(name: str = "heldout") -> tuple[SuiteWorld, ...]:
    """The worlds of suite `name` (or of the suite it is an alias of), the same on every call and
    machine; a world in two suites is the same world (heldout_small is part of heldout)."""
    return _suite(suite_name(name))


@cache
def _suite(name: str) -> tuple[SuiteWorld, ...]:
    return tuple(
        _named(item) if isinstance(item, str) else _generated(*item) for item in _CONTENTS[name]
    )


def suite_manifest(suite: tuple[SuiteWorld, ...]) -> dict:
    """JSON-ready description of a suite; `hash` changes when any world's geometry, name, kind
    or scoring does (not with textures)."""
    worlds = [
        {
            "name": w.name,
            "kind": w.kind,
            "scoring": w.scoring,
            "length_m": round(w.world.length, 3),
            "fingerprint": w.fingerprint,
        }
        for w in suite
    ]
    keyed = [[w["name"], w["kind"], w["scoring"], w["fingerprint"]] for w in worlds]
    return {"hash": hashlib.sha256(json.dumps(keyed).encode()).hexdigest(), "worlds": worlds}


def dataset_fingerprints(scale: str, seed: int) -> dict[str, dict[str, str]]:
    """Per split {world name: fingerprint} of the worlds `record_dataset(scale, seed)` flies."""
    return {
        split: {w.name: geometry_fingerprint(w) for w in worlds}
        for split, worlds in dataset_worlds(scale, seed).items()
    }
