"""The pictures a flight run leaves: flight.png with a title, legend and scale bar outside the
map, suite.png with the success rate in its title, readable labels and a colour per seed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mulvprl.control.flight import FlightRecord
from mulvprl.control.recording import draw_flight, draw_suite
from mulvprl.sim import named_world
from mulvprl.sim.pictures import COLLISION, PATH_COLOURS, text_size


def _record(world_name: str, outcome: str, seed: int, bend: float = 0.0) -> FlightRecord:
    world = named_world(world_name)
    start = np.asarray(world.start.xy, dtype=float)
    t = np.linspace(0.0, 1.0, 40)[:, None]
    xy = start + t * (world.centreline[min(8, len(world.centreline) - 1)] - start)
    xy[:, 1] += bend * np.sin(np.pi * t[:, 0])
    return FlightRecord(
        world=world_name,
        outcome=outcome,
        dt=0.1,
        poses=np.c_[xy, np.zeros(len(xy))],
        progress_m=3.0,
        world_length_m=10.0,
        seed=seed,
    )


def _rows_with(image: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    return np.flatnonzero((image == np.array(colour, dtype=np.uint8)).all(axis=2).any(axis=1))


def _wall_rows(image: np.ndarray) -> np.ndarray:
    return np.flatnonzero((image == 0).all(axis=2).sum(axis=1) > 60)  # not the legend swatch


def test_flight_picture_has_title_legend_and_scale_bar_outside_the_map() -> None:
    world = named_world("office")
    record = _record("office", "collision", seed=3)
    image = draw_flight(world, record, "mulvprl")
    assert image.ndim == 3 and max(image.shape[:2]) >= 600
    other = draw_flight(world, replace(record, outcome="timeout"), "dronet_sl")
    changed = np.flatnonzero((image != other).any(axis=(1, 2)))
    walls = _wall_rows(image)
    title = changed[changed < walls.min()]
    assert title.size  # the system and the outcome are written above the walls
    # the collision cross is drawn twice: where the flight ended and in the legend below
    red = _rows_with(image, COLLISION)
    assert red.min() <= walls.max() and red.max() > walls.max() + 10
    # the legend's path swatch and the scale bar sit below the map
    assert _rows_with(image, PATH_COLOURS[0]).max() > walls.max() + 10


def test_suite_picture_colours_each_seed_and_titles_the_success_rate() -> None:
    worlds = [named_world("office"), named_world("corridor1")]
    records = [
        [_record(w.name, "collision", seed, bend=0.3 * seed) for seed in (0, 1, 2)] for w in worlds
    ]
    records[1][0] = replace(records[1][0], outcome="reached_end")
    image = draw_suite(worlds, records, "mulvprl", "heldout")
    for colour in PATH_COLOURS[:3]:  # every seed's path in its own colour, though all collided
        assert (image == np.array(colour, dtype=np.uint8)).all(axis=2).sum() > 50
    without = draw_suite(worlds, [[replace(r, outcome="timeout") for r in f] for f in records])
    header = np.flatnonzero((image != without).any(axis=(1, 2)))
    assert header.min() < _wall_rows(image).min()  # the success rate is in the title


def test_suite_labels_are_at_least_13_px_tall() -> None:
    world = named_world("office")
    image = draw_suite([world], [[_record("office", "collision", 0)]], "mulvprl", "heldout")
    walls = _wall_rows(image)
    below = image[walls.max() + 3 :]
    ink = np.flatnonzero((below.astype(int).sum(axis=2) < 720).any(axis=1))  # not near-white
    runs = np.split(ink, np.flatnonzero(np.diff(ink) > 1) + 1)
    assert max(len(r) for r in runs) >= 13  # "seed 0: collision, 30%" below the map
    assert text_size("seed 0: collision")[1] >= 13
