"""The named test worlds of the paper's flights (SPEC §5) and the procedural training worlds."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from mulvprl.errors import MulvprlError
from mulvprl.sim.dynamics import Pose
from mulvprl.sim.layout import Layout, turtle
from mulvprl.sim.world import World

NAMED_WORLDS: tuple[str, ...] = ("corridor1", "corridor2", "deadend", "office")
WORLD_KINDS: tuple[str, ...] = ("corridor", "rooms", "office")  # what the recorder draws from
WORLD_MIX = (0.5, 0.35, 0.15)  # their shares by default (the recorder's `world_mix`)
ROUTE = "route"  # a corridor with turns and S-bends only: the held-out suite's arrival worlds
_D = math.radians
_END_ROOM = 1.0  # metres of corridor beyond the end of the centreline, closed by a wall


def _pieces_path(pieces: list[tuple[float, float, float]]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Centreline through (length, turn, width) pieces from the origin heading +x, and the
    sub-polylines of each piece (to draw them at their own width)."""
    pose = (0.0, 0.0, 0.0)
    path, parts = [np.zeros((1, 2))], []
    for length, turn, _ in pieces:
        part = turtle(pose, [(length, turn)])
        heading = pose[2] + turn
        pose = (float(part[-1, 0]), float(part[-1, 1]), heading)
        parts.append(part)
        path.append(part[1:])
    return np.concatenate(path), parts


def _corridor_layout(pieces: list[tuple[float, float, float]]) -> tuple[Layout, np.ndarray]:
    path, parts = _pieces_path(pieces)
    layout = Layout()
    for part, (_, _, width) in zip(parts, pieces, strict=True):
        layout.corridor(part, width)
    first, last = pieces[0][2], pieces[-1][2]
    back = path[0] - _END_ROOM * _unit(path[1] - path[0])
    ahead = path[-1] + _END_ROOM * _unit(path[-1] - path[-2])
    layout.corridor(np.stack([back, path[0]]), first)
    layout.corridor(np.stack([path[-1], ahead]), last)
    return layout, path


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.hypot(*v)), 1e-12)


def _start(path: np.ndarray) -> Pose:
    v = path[1] - path[0]
    return Pose(float(path[0, 0]), float(path[0, 1]), math.atan2(v[1], v[0]))


def _corridor1(rng: np.random.Generator) -> World:
    pieces = [
        (20.0, 0.0, 1.8),
        (3.5, _D(45), 1.6),
        (3.5, _D(-45), 1.6),
        (8.0, 0.0, 1.6),
        (3.0, _D(-40), 1.4),
        (3.0, _D(40), 1.4),
        (6.0, 0.0, 1.5),
    ]
    layout, path = _corridor_layout(pieces)
    return layout.build("corridor1", _start(path), path, rng)


def _corridor2(rng: np.random.Generator) -> World:
    pieces = [
        (16.0, 0.0, 2.0),
        (2.2, _D(90), 1.6),
        (10.0, 0.0, 1.6),
        (3.2, _D(-40), 1.5),
        (3.2, _D(40), 1.5),
        (13.0, 0.0, 1.4),
    ]
    layout, path = _corridor_layout(pieces)
    return layout.build("corridor2", _start(path), path, rng)


def _deadend(rng: np.random.Generator) -> World:
    layout, path = _corridor_layout([(16.0, 0.0, 1.8)])
    layout.corridor(np.array([[9.0, 0.0], [9.0, 7.0]]), 1.6)  # the branch that ends in a wall
    layout.corridor(np.array([[9.0, 0.0], [9.0, -2.5]]), 1.6)  # a short stub opposite
    return layout.build("deadend", _start(path), path, rng)


def _office_path(length: float, width: float, inset: float, r: float = 0.6) -> np.ndarray:
    a, b = length - 2 * inset - 2 * r, width - 2 * inset - 2 * r
    q = _D(90) * r
    return turtle(
        (inset + r, inset, 0.0),
        [(a, 0.0), (q, _D(90)), (b, 0.0), (q, _D(90)), (a, 0.0), (q, _D(90)), (0.6 * b, 0.0)],
    )


def _office(rng: np.random.Generator) -> World:
    """The enclosed 6.0 × 4.6 m office: a table with chairs in the middle, cabinets, clutter."""
    layout = Layout()
    layout.room((3.0, 2.3), (6.0, 4.6))
    layout.box((3.0, 2.3), (2.4, 1.0))  # table
    for cx in (2.4, 3.6):
        layout.box((cx, 1.5), (0.45, 0.45), rng.uniform(-0.2, 0.2))  # chairs
        layout.box((cx, 3.1), (0.45, 0.45), rng.uniform(-0.2, 0.2))
    layout.box((5.8, 2.3), (0.4, 1.2))  # cabinet
    layout.box((2.2, 4.45), (1.2, 0.3))  # shelf
    layout.pillar((0.3, 4.3), 0.18)  # plant
    layout.box((4.0, 0.15), (0.6, 0.3))  # radiator
    path = _office_path(6.0, 4.6, 0.8)
    return layout.build("office", _start(path), path, rng)


_BUILDERS = {
    "corridor1": _corridor1,
    "corridor2": _corridor2,
    "deadend": _deadend,
    "office": _office,
}


@lru_cache(maxsize=len(NAMED_WORLDS))
def named_world(name: str) -> World:
    """One of the fixed held-out test worlds; the same world on every call and machine."""
    if name not in _BUILDERS:
        raise MulvprlError(f"world {name!r}: expected one of {', '.join(NAMED_WORLDS)}")
    seed = NAMED_WORLDS.index(name) + 7919
    return _BUILDERS[name](np.random.default_rng(seed))


# -- procedural worlds --------------------------------------------------------------------------
def _random_pieces(
    rng: np.random.Generator, rooms: bool, branches: bool = True, width_scale: float = 1.0
) -> tuple[list, list, list]:
    """Pieces (length, turn, width) plus side stubs and rooms keyed by piece index; widths are
    1.4–3.0 m × `width_scale`.

    Without `branches` the straight pieces that would carry a stub or a room stay plain (and
    draw nothing more), so a route has no junction; with it the draws are the recorder's.
    """
    w = float(rng.uniform(1.4, 3.0))
    target = rng.uniform(30.0, 55.0)
    pieces: list[tuple[float, float, float]] = []
    stubs: list[tuple[int, float, float, float]] = []  # piece, side, length, width
    room_at: list[tuple[int, float]] = []  # piece, room width
    total, last_sign = 0.0, float(rng.choice([-1.0, 1.0]))
    while total < target:
        width = float(np.clip(w * rng.uniform(0.85, 1.15), 1.4, 3.0)) * width_scale
        r = rng.random()
        if r < 0.3 or not pieces:
            pieces.append((float(rng.uniform(3.0, 10.0)), 0.0, width))
        elif r < 0.55:
            angle, radius = _D(rng.uniform(20, 50)), rng.uniform(max(width, 2.5), 7.0)
            sign = float(rng.choice([-1.0, 1.0]))
            pieces += [
                (radius * angle, sign * angle, width),
                (radius * angle, -sign * angle, width),
            ]
        elif r < 0.8:
            angle = _D(rng.uniform(30, 90))
            radius = rng.uniform(width / 2 + 0.3, width / 2 + 1.5)
            sign = -last_sign if rng.random() < 0.7 else last_sign
            last_sign = sign
            pieces.append((radius * angle, sign * angle, width))
        else:
            pieces.append((float(rng.uniform(4.0, 8.0)), 0.0, width))
            if branches and rooms and rng.random() < 0.6:
                room_at.append((len(pieces) - 1, float(rng.uniform(width + 1.5, 6.5))))
            elif branches:
                sides = [-1.0, 1.0] if rng.random() < 0.3 else [float(rng.choice([-1.0, 1.0]))]
                for side in sides:
                    stubs.append(
                        (len(pieces) - 1, side, rng.uniform(1.5, 6.0), rng.uniform(1.2, width))
                    )
        total = sum(p[0] for p in pieces)
    return pieces, stubs, room_at


def _overlaps(points: np.ndarray, s: np.ndarray, radius: np.ndarray) -> bool:
    """True when two parts of the world far apart along the path come close in the plane."""
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    rr = radius[:, None] + radius[None]
    far_along = np.abs(s[:, None] - s[None]) > rr + 2.0
    return bool(np.any(far_along & (d < rr + 0.6)))


def _clutter(
    rng: np.random.Generator,
    layout: Layout,
    centre: np.ndarray,
    heading: float,
    size: tuple[float, float],
) -> None:
    """Boxes, pillars and chairs in a room, at least 0.6 m from the path through its middle."""
    c, s = math.cos(heading), math.sin(heading)
    for _ in range(int(rng.integers(2, 7))):
        kind = rng.random()
        half = 0.2 if kind < 0.3 else float(rng.uniform(0.15, 0.6))
        along = rng.uniform(-size[0] / 2 + half, size[0] / 2 - half)
        across = rng.choice([-1.0, 1.0]) * rng.uniform(
            0.6 + half, max(0.6 + half, size[1] / 2 - 0.05)
        )
        if abs(across) + half > size[1] / 2:
            continue
        pos = (float(centre[0] + along * c - across * s), float(centre[1] + along * s + across * c))
        if kind < 0.3:
            layout.pillar(pos, half)
        else:
            layout.box(
                pos, (2 * half, float(rng.uniform(0.3, 2 * half))), heading + rng.uniform(-0.4, 0.4)
            )


def _direction(part: np.ndarray) -> float:
    """Overall heading (rad) of a piece of path, first point to last."""
    v = part[-1] - part[0]
    return math.atan2(v[1], v[0])


def _wall_box(rng: np.random.Generator, layout: Layout, part: np.ndarray, width: float) -> None:
    """A box against one wall of a straight corridor piece, 0.55 m clear of its middle line."""
    depth_max = width / 2 - 0.55
    if depth_max < 0.15 or len(part) < 2:
        return
    p = part[int(rng.integers(0, len(part)))]
    side = float(rng.choice([-1.0, 1.0]))
    heading = _direction(part)
    depth = float(rng.uniform(0.15, depth_max))
    off = width / 2 - depth / 2 + 0.05  # 0.05 m into the wall: one outline, no gap behind it
    normal = heading + side * _D(90)
    centre = (float(p[0] + off * math.cos(normal)), float(p[1] + off * math.sin(normal)))
    layout.box(centre, (float(rng.uniform(0.3, 1.2)), depth + 0.1), heading)


def _procedural_corridor(
    rng: np.random.Generator,
    name: str,
    rooms: bool,
    branches: bool = True,
    width_scale: float = 1.0,
    clutter: float = 0.0,
    clutter_rng: np.random.Generator | None = None,
) -> World:
    """Random pieces, side stubs and rooms, re-drawn until no two distant parts touch."""
    for _ in range(200):
        pieces, stubs, room_at = _random_pieces(rng, rooms, branches, width_scale)
        path, parts = _pieces_path(pieces)
        starts = np.cumsum([0.0] + [p[0] for p in pieces])
        # footprint samples: (point, arc length of the path they belong to, half-extent)
        pts, ss = [path], [np.linspace(0, starts[-1], len(path))]
        rad = [np.full(len(path), max(p[2] for p in pieces) / 2)]
        extras = []
        for k, side, length, width in stubs:
            mid = parts[k][len(parts[k]) // 2]
            hd = _direction(parts[k]) + side * _D(90)
            end = mid + length * np.array([math.cos(hd), math.sin(hd)])
            extras.append(("stub", mid, end, width))
            line = np.linspace(mid, end, max(2, int(length / 0.5)))
            pts.append(line)
            ss.append(np.full(len(line), starts[k] + pieces[k][0] / 2))
            rad.append(np.full(len(line), width / 2))
        for k, room_w in room_at:
            mid = parts[k][len(parts[k]) // 2]
            hd = _direction(parts[k])
            extras.append(("room", mid, hd, (pieces[k][0], room_w)))
            line = parts[k]
            pts.append(line)
            ss.append(np.linspace(starts[k], starts[k + 1], len(line)))
            rad.append(np.full(len(line), room_w / 2))
        if not _overlaps(
            np.concatenate(pts)[::2], np.concatenate(ss)[::2], np.concatenate(rad)[::2]
        ):
            break
    else:
        raise MulvprlError(f"world {name!r}: could not lay out a non-overlapping corridor")
    layout, path = _corridor_layout(pieces)
    for kind, a, b, c in extras:
        if kind == "stub":
            layout.corridor(np.stack([a, b]), c)
        else:
            layout.room((float(a[0]), float(a[1])), c, b)
            _clutter(rng, layout, a, b, c)
    for part, (_, turn, width) in zip(parts, pieces, strict=True):
        if turn == 0.0 and width >= 2.2 and rng.random() < 0.4:  # a pillar against the wall
            r = min(0.25, width / 2 - 0.65)
            p = part[len(part) // 2]
            hd = _direction(part) + rng.choice([-1.0, 1.0]) * _D(90)
            off = width / 2 - r
            layout.pillar((float(p[0] + off * math.cos(hd)), float(p[1] + off * math.sin(hd))), r)
    if clutter > 0.0 and clutter_rng is not None:
        for part, (_, turn, width) in zip(parts, pieces, strict=True):
            if turn == 0.0 and clutter_rng.random() < clutter:
                _wall_box(clutter_rng, layout, part, width)
    return layout.build(name, _start(path), path, rng)


def _procedural_office(
    rng: np.random.Generator,
    name: str,
    size_scale: float = 1.0,
    clutter: float = 0.0,
    clutter_rng: np.random.Generator | None = None,
) -> World:
    length = float(rng.uniform(5.0, 9.0)) * size_scale
    width = float(rng.uniform(4.0, 7.0)) * size_scale
    inset = 0.8
    layout = Layout()
    layout.room((length / 2, width / 2), (length, width))
    for _ in range(int(rng.integers(2, 6))):  # clutter inside the loop, 0.6 m clear of the path
        half = float(rng.uniform(0.15, 0.5))
        lo = inset + 0.6 + half
        if min(length, width) <= 2 * lo:
            continue
        pos = (float(rng.uniform(lo, length - lo)), float(rng.uniform(lo, width - lo)))
        if rng.random() < 0.3:
            layout.pillar(pos, half)
        else:
            layout.box(pos, (2 * half, float(rng.uniform(0.3, 2 * half))), rng.uniform(0, math.pi))
    for _ in range(int(rng.integers(1, 4))):  # furniture against the walls
        along = rng.uniform(0.4, length - 0.4)
        side = float(rng.choice([0.15, width - 0.15]))
        layout.box((along, side), (rng.uniform(0.4, 1.2), 0.3))
    if clutter > 0.0 and clutter_rng is not None:  # more furniture, one chance per wall
        for wall in range(4):
            if clutter_rng.random() < clutter:
                span = length if wall < 2 else width
                along = float(clutter_rng.uniform(0.4, span - 0.4))
                size = (float(clutter_rng.uniform(0.4, 1.2)), 0.3)
                if wall < 2:
                    layout.box((along, 0.15 if wall == 0 else width - 0.15), size)
                else:
                    layout.box((0.15 if wall == 2 else length - 0.15, along), size, _D(90))
    path = _office_path(length, width, inset)
    return layout.build(name, _start(path), path, rng)


def generate_world(
    rng: np.random.Generator,
    kind: str | None = None,
    name: str | None = None,
    *,
    width_scale: float = 1.0,
    clutter: float = 0.0,
    clutter_rng: np.random.Generator | None = None,
) -> World:
    """A fresh world: 'corridor' (bends, L-turns, junctions, dead ends), 'rooms' (corridors
    through cluttered rooms), 'office' (one cluttered room), random among these when None, or
    'route' (the corridor's bends and L-turns without junctions, stubs or rooms: one way on).

    Domain randomisation: `width_scale` scales corridor widths (an office's size); `clutter` is
    the chance that each straight corridor piece (each office wall) gets a box against a wall,
    drawn from `clutter_rng` so that the rest of the world is drawn as without it."""
    if kind is None:
        kind = str(rng.choice(WORLD_KINDS, p=list(WORLD_MIX)))
    if kind not in (*WORLD_KINDS, ROUTE):
        raise MulvprlError(f"kind={kind!r}: expected one of {', '.join((*WORLD_KINDS, ROUTE))}")
    name = name or f"{kind}-{int(rng.integers(1 << 32)):08x}"
    if kind == "office":
        return _procedural_office(rng, name, width_scale, clutter, clutter_rng)
    return _procedural_corridor(
        rng, name, kind == "rooms", kind != ROUTE, width_scale, clutter, clutter_rng
    )
