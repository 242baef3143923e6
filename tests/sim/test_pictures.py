"""The simulator's pictures: maps large enough to read with their title above the walls, and
contact-sheet captions that fit their cells."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mulvprl.sim import named_world
from mulvprl.sim.pictures import contact_sheet, draw_map


def _office_paths() -> tuple[list[np.ndarray], list[np.ndarray]]:
    world = named_world("office")
    line = np.linspace(world.start.xy, world.centreline[len(world.centreline) // 2], 30)
    return [np.c_[line, np.zeros(30)]], [np.c_[line[:15], np.zeros(15)]]


def test_a_map_is_at_least_600_px_on_its_long_side() -> None:
    steer, coll = _office_paths()
    image = draw_map(named_world("office"), steer, coll)
    assert image.ndim == 3 and max(image.shape[:2]) >= 600


def test_the_title_is_drawn_above_the_walls_not_over_them() -> None:
    world = named_world("office")
    steer, coll = _office_paths()
    a = draw_map(replace(world, name="office"), steer, coll)
    b = draw_map(replace(world, name="elsewhere"), steer, coll)
    title_rows = np.flatnonzero((a != b).any(axis=(1, 2)))
    assert title_rows.size  # the name is drawn
    walls = np.flatnonzero((a == 0).all(axis=2).sum(axis=1) > 20)  # rows crossed by a black wall
    assert title_rows.max() < walls.min()


def test_contact_sheet_captions_stay_inside_their_cell() -> None:
    frames = [np.full((48, 64), 128, dtype=np.uint8) for _ in range(2)]
    long = "validation coll 1 0.93m and more words than a narrow frame can hold"
    sheet = contact_sheet(frames, [long, ""], columns=2)
    cell = sheet.shape[1] // 2
    frame_h = cell * 48 // 64
    captions = sheet[frame_h:]
    ink = captions < 128
    assert ink[:, : cell - 2].any()  # the caption is written ...
    assert not ink[:, cell - 2 :].any()  # ... and never runs into the neighbour or the edge
    alone = contact_sheet(frames[:1], [long], columns=1)
    assert not (alone[frame_h:, -2:] < 128).any()
