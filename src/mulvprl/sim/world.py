"""A 2-D indoor world: wall segments, a free-space centreline, and the geometric queries on them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mulvprl.errors import MulvprlError
from mulvprl.sim.dynamics import BODY_RADIUS, Pose
from mulvprl.sim.textures import ATLAS_PX_PER_M, FLOOR_TILES, Lighting

MAX_RANGE = 100.0  # metres; what a ray that hits nothing reports
_NEAR = 8.0  # rays are first cast against the segments within this radius (exact, see cast)


@dataclass(eq=False)
class World:
    """Walls and obstacles as segments, with their textures; treat instances as immutable.

    `segments` rows are (x0, y0, x1, y1) in metres; segment i is textured by atlas columns starting
    at `seg_u[i]` metres. `centreline` is the free-space path from start to end that the expert
    follows and that closed-loop flight measures progress along. `strips` lists the atlas's
    strips, (length in metres, True for an obstacle), so the walls can be textured anew.
    """

    name: str
    segments: np.ndarray
    start: Pose
    centreline: np.ndarray
    atlas: np.ndarray
    seg_u: np.ndarray
    floor: np.ndarray
    lighting: Lighting = field(default_factory=Lighting)
    wall_height: float = 2.6
    end_margin: float = 0.5
    strips: tuple[tuple[float, bool], ...] = ()
    seg_len: np.ndarray = field(init=False, repr=False)
    seg_dir: np.ndarray = field(init=False, repr=False)
    _cum: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.segments = np.asarray(self.segments, dtype=np.float64).reshape(-1, 4)
        self.centreline = np.asarray(self.centreline, dtype=np.float64)
        if self.segments.shape[0] == 0:
            raise MulvprlError(f"world {self.name!r}: expected at least one wall segment")
        if self.centreline.ndim != 2 or self.centreline.shape[0] < 2:
            raise MulvprlError(f"world {self.name!r}: centreline must be an (M>=2, 2) array")
        edge = self.segments[:, 2:] - self.segments[:, :2]
        self.seg_len = np.linalg.norm(edge, axis=1)
        self.seg_dir = edge / np.maximum(self.seg_len, 1e-12)[:, None]
        steps = np.linalg.norm(np.diff(self.centreline, axis=0), axis=1)
        self._cum = np.concatenate([[0.0], np.cumsum(steps)])

    @property
    def length(self) -> float:
        """Length of the centreline in metres."""
        return float(self._cum[-1])

    @property
    def atlas_px_per_m(self) -> float:
        return ATLAS_PX_PER_M

    @property
    def floor_period(self) -> float:
        """Metres covered by one repetition of the floor texture."""
        return FLOOR_TILES * self.lighting.tile_size

    # -- ray casting -------------------------------------------------------------------------
    def cast(
        self, origins: np.ndarray, angles: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nearest hit of each ray: (distance, segment index, fraction along the segment).

        `origins` is (2,) or (R, 2), `angles` (R,). Rays are first tested against the segments
        near the origins only; a ray whose hit lies beyond that radius is re-cast against all
        segments, so the answer is exact while most of the work stays small.
        """
        angles = np.asarray(angles, dtype=np.float64).reshape(-1)
        o = np.broadcast_to(np.asarray(origins, dtype=np.float64), (angles.size, 2))
        d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        centre = o.mean(axis=0)
        spread = float(np.max(np.linalg.norm(o - centre, axis=1), initial=0.0))
        near = np.flatnonzero(self._point_segment_distance(centre) <= _NEAR + spread)
        dist, seg, frac = self._cast_subset(o, d, near)
        far = np.flatnonzero(dist > _NEAR)
        if far.size:
            fd, fs, ff = self._cast_subset(o[far], d[far], np.arange(self.segments.shape[0]))
            dist[far], seg[far], frac[far] = fd, fs, ff
        return np.minimum(dist, MAX_RANGE), seg, frac

    def _cast_subset(
        self, o: np.ndarray, d: np.ndarray, idx: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = o.shape[0]
        if idx.size == 0:
            return np.full(n, np.inf), np.zeros(n, dtype=np.intp), np.zeros(n)
        a = self.segments[idx, :2]
        e = self.segments[idx, 2:] - a
        ax = a[None, :, 0] - o[:, 0:1]
        ay = a[None, :, 1] - o[:, 1:2]
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / (d[:, 0:1] * e[None, :, 1] - d[:, 1:2] * e[None, :, 0])
            t = (ax * e[None, :, 1] - ay * e[None, :, 0]) * inv
            s = (ax * d[:, 1:2] - ay * d[:, 0:1]) * inv
        t[~((t > 1e-9) & (s >= 0.0) & (s <= 1.0))] = np.inf
        j = np.argmin(t, axis=1)
        rows = np.arange(n)
        return t[rows, j], idx[j], np.clip(s[rows, j], 0.0, 1.0)

    def ray_distance(self, xy: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Distance (m) to the first wall or obstacle along each ray; MAX_RANGE when none."""
        return self.cast(xy, angles)[0]

    # -- clearance and collision -------------------------------------------------------------
    def _point_segment_distance(self, xy: np.ndarray) -> np.ndarray:
        p = np.asarray(xy, dtype=np.float64)[..., None, :]
        a = self.segments[:, :2]
        e = self.segments[:, 2:] - a
        t = np.clip(np.sum((p - a) * e, axis=-1) / np.maximum(self.seg_len**2, 1e-12), 0.0, 1.0)
        return np.linalg.norm(p - a - t[..., None] * e, axis=-1)

    def clearance(self, xy: np.ndarray) -> np.ndarray | float:
        """Distance from each point (..., 2) to the nearest wall or obstacle."""
        c = self._point_segment_distance(xy).min(axis=-1)
        return float(c) if np.ndim(c) == 0 else c

    def collides(self, xy: np.ndarray, radius: float = BODY_RADIUS) -> bool | np.ndarray:
        """True where a body of `radius` centred at xy touches a wall or obstacle."""
        c = np.asarray(self.clearance(xy)) < radius
        return bool(c) if c.ndim == 0 else c

    # -- the centreline ----------------------------------------------------------------------
    def progress(self, xy: np.ndarray) -> np.ndarray | float:
        """Metres along the centreline of the nearest centreline point to each xy (..., 2)."""
        p = np.asarray(xy, dtype=np.float64)[..., None, :]
        a = self.centreline[:-1]
        e = np.diff(self.centreline, axis=0)
        l2 = np.maximum(np.sum(e * e, axis=1), 1e-12)
        t = np.clip(np.sum((p - a) * e, axis=-1) / l2, 0.0, 1.0)
        d2 = np.sum((p - a - t[..., None] * e) ** 2, axis=-1)
        k = np.argmin(d2, axis=-1)
        s = self._cum[k] + np.take_along_axis(t, k[..., None], axis=-1)[..., 0] * np.sqrt(l2[k])
        return float(s) if np.ndim(s) == 0 else s

    def point_at(self, s: np.ndarray | float) -> np.ndarray:
        """Centreline point(s) at arc length s (clamped to the path)."""
        s = np.clip(s, 0.0, self.length)
        return np.stack(
            [
                np.interp(s, self._cum, self.centreline[:, 0]),
                np.interp(s, self._cum, self.centreline[:, 1]),
            ],
            axis=-1,
        )

    def heading_at(self, s: np.ndarray | float) -> np.ndarray | float:
        """Direction (rad) of the centreline at arc length s."""
        k = np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._cum) - 2)
        e = self.centreline[k + 1] - self.centreline[k]
        h = np.arctan2(e[..., 1], e[..., 0])
        return float(h) if np.ndim(h) == 0 else h

    def end_reached(self, xy: np.ndarray) -> bool:
        """True within `end_margin` metres of the end of the centreline."""
        return bool(self.progress(xy) >= self.length - self.end_margin)
