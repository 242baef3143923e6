"""Build worlds from free-space shapes: rasterise corridors and rooms, carve obstacles, trace walls.

Drawing the free space and tracing its outline (OpenCV contours) turns any union of corridors,
junctions and rooms into clean wall segments without polygon-boolean code.
"""

from __future__ import annotations

import itertools
import math

import cv2
import numpy as np

from mulvprl.sim.dynamics import Pose
from mulvprl.sim.textures import (
    ATLAS_PX_PER_M,
    Lighting,
    floor_texture,
    obstacle_strip,
    wall_strip,
)
from mulvprl.sim.world import World

_SHIFT = 4  # sub-pixel bits for cv2.fillPoly


def rect(centre: tuple[float, float], size: tuple[float, float], yaw: float = 0.0) -> np.ndarray:
    """Corners (4, 2) of a rectangle of size (length along yaw, width) centred at `centre`."""
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = size[0] / 2.0, size[1] / 2.0
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(centre, dtype=np.float64)


def disc(centre: tuple[float, float] | np.ndarray, radius: float, n: int = 24) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return np.asarray(centre, dtype=np.float64) + radius * np.stack([np.cos(a), np.sin(a)], 1)


class Layout:
    """Collects free shapes (corridors, rooms) and solid ones (obstacles), then builds a World."""

    def __init__(self, resolution: float = 0.04) -> None:
        self.resolution = resolution
        self.free: list[np.ndarray] = []
        self.solid: list[np.ndarray] = []

    def corridor(self, points: np.ndarray, width: float) -> None:
        """Free space of `width` around a polyline; joints are rounded, ends are square."""
        points = np.asarray(points, dtype=np.float64)
        for p, q in itertools.pairwise(points):
            v = q - p
            length = float(np.hypot(*v))
            if length > 1e-9:
                self.free.append(rect(tuple((p + q) / 2), (length, width), math.atan2(v[1], v[0])))
        self.free.extend(disc(p, width / 2.0) for p in points[1:-1])

    def room(
        self, centre: tuple[float, float], size: tuple[float, float], yaw: float = 0.0
    ) -> None:
        self.free.append(rect(centre, size, yaw))

    def box(self, centre: tuple[float, float], size: tuple[float, float], yaw: float = 0.0) -> None:
        self.solid.append(rect(centre, size, yaw))

    def pillar(self, centre: tuple[float, float], radius: float) -> None:
        self.solid.append(disc(centre, radius, 12))

    def build(
        self,
        name: str,
        start: Pose,
        centreline: np.ndarray,
        rng: np.random.Generator,
        lighting: Lighting | None = None,
        wall_height: float = 2.6,
    ) -> World:
        """Rasterise, trace the outline of the free space, and texture every traced wall."""
        lighting = lighting or Lighting.random(rng)
        allpts = np.concatenate(self.free + self.solid)
        origin = allpts.min(axis=0) - 0.5
        size = np.ceil((allpts.max(axis=0) + 0.5 - origin) / self.resolution).astype(int)
        mask = np.zeros((size[1], size[0]), dtype=np.uint8)
        scale = (1 << _SHIFT) / self.resolution

        def fill(polys: list[np.ndarray], value: int) -> None:
            for p in polys:  # one at a time: fillPoly would leave the overlaps empty (even-odd)
                pts = np.round((p - origin) * scale).astype(np.int32)
                cv2.fillConvexPoly(mask, pts, value, lineType=cv2.LINE_8, shift=_SHIFT)

        fill(self.free, 255)
        fill(self.solid, 0)
        contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
        segments, seg_u, strips, specs = [], [], [], []
        u0 = 0.0
        for contour, h in zip(contours, hierarchy[0], strict=True):
            poly = cv2.approxPolyDP(contour, 1.2, True)[:, 0, :].astype(np.float64)
            if poly.shape[0] < 3:
                continue
            poly = poly * self.resolution + origin
            seg = np.concatenate([poly, np.roll(poly, -1, axis=0)], axis=1)
            lengths = np.linalg.norm(seg[:, 2:] - seg[:, :2], axis=1)
            total = float(lengths.sum())
            make = wall_strip if h[3] < 0 else obstacle_strip
            strip = make(rng, total, wall_height)
            specs.append((total, bool(h[3] >= 0)))
            segments.append(seg)
            seg_u.append(u0 + np.concatenate([[0.0], np.cumsum(lengths)[:-1]]))
            strips.append(strip)
            u0 += strip.shape[1] / ATLAS_PX_PER_M
        atlas = np.concatenate(strips, axis=1)
        return World(
            name=name,
            segments=np.concatenate(segments),
            start=start,
            centreline=np.asarray(centreline, dtype=np.float64),
            atlas=atlas,
            seg_u=np.concatenate(seg_u),
            floor=floor_texture(rng, lighting),
            lighting=lighting,
            wall_height=wall_height,
            strips=tuple(specs),
        )


def turtle(
    start: tuple[float, float, float], moves: list[tuple[float, float]], step: float = 0.25
) -> np.ndarray:
    """Densely sampled path from (x, y, yaw) through moves (length, turn): turn 0 is straight,
    otherwise an arc of that length turning by `turn` radians (positive = left)."""
    x, y, yaw = start
    pts = [(x, y)]
    for length, turn in moves:
        n = max(1, math.ceil(length / step))
        for _ in range(n):
            if turn == 0.0:
                x, y = x + length / n * math.cos(yaw), y + length / n * math.sin(yaw)
            else:
                radius = length / turn
                dyaw = turn / n
                x += radius * (math.sin(yaw + dyaw) - math.sin(yaw))
                y -= radius * (math.cos(yaw + dyaw) - math.cos(yaw))
                yaw += dyaw
            pts.append((x, y))
    return np.array(pts)
