"""Procedural wall, obstacle and floor textures: the cues (doors, posters, skirting, lamps)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ATLAS_PX_PER_M = 20.0
FLOOR_TILES = 4  # the floor texture repeats every FLOOR_TILES × tile_size metres


@dataclass(frozen=True)
class Lighting:
    """Per-world light: gain, ambient share, fall-off with distance, floor and ceiling tones."""

    gain: float = 1.0
    ambient: float = 0.6
    falloff: float = 0.08  # 1 / (1 + falloff · d)
    floor_tone: float = 95.0
    ceiling_tone: float = 200.0
    tile_size: float = 0.6

    @classmethod
    def random(cls, rng: np.random.Generator) -> Lighting:
        return cls(
            gain=float(rng.uniform(0.75, 1.15)),
            ambient=float(rng.uniform(0.5, 0.75)),
            falloff=float(rng.uniform(0.04, 0.14)),
            floor_tone=float(rng.uniform(60.0, 135.0)),
            ceiling_tone=float(rng.uniform(150.0, 225.0)),
            tile_size=float(rng.uniform(0.4, 0.9)),
        )


def _rows_z(height_m: float) -> np.ndarray:
    """Height (m) of each atlas row centre; row 0 touches the ceiling."""
    n = round(height_m * ATLAS_PX_PER_M)
    return height_m - (np.arange(n) + 0.5) / ATLAS_PX_PER_M


def _cols(u0: float, u1: float, n: int) -> slice:
    return slice(max(0, int(u0 * ATLAS_PX_PER_M)), min(n, int(np.ceil(u1 * ATLAS_PX_PER_M))))


def _rows(z0: float, z1: float, z: np.ndarray) -> slice:
    idx = np.flatnonzero((z >= z0) & (z < z1))
    return slice(int(idx[0]), int(idx[-1]) + 1) if idx.size else slice(0, 0)


def wall_strip(rng: np.random.Generator, length_m: float, height_m: float) -> np.ndarray:
    """A wall of `length_m`: slowly varying tone, skirting, doors, posters, lamps."""
    n = int(np.ceil(length_m * ATLAS_PX_PER_M)) + 2
    z = _rows_z(height_m)
    base = rng.uniform(105.0, 190.0)
    knots = np.arange(0.0, length_m + 8.0, rng.uniform(2.5, 6.0))
    slow = np.interp(np.arange(n) / ATLAS_PX_PER_M, knots, rng.normal(0.0, 16.0, knots.size))
    img = base + slow[None, :] + 12.0 * (z[:, None] / height_m - 0.5)
    img = img + rng.normal(0.0, 4.0, img.shape)
    seams = np.arange(rng.uniform(0, 1), length_m, rng.uniform(1.2, 2.4))
    img[:, np.clip((seams * ATLAS_PX_PER_M).astype(int), 0, n - 1)] -= 18.0
    img[_rows(0.0, rng.uniform(0.08, 0.16), z)] = base * rng.uniform(0.3, 0.55)

    u = rng.uniform(0.5, 3.0)
    while u < length_m - 1.2:
        if rng.random() < 0.55:  # a door with its frame and handle
            tone = rng.choice([rng.uniform(35.0, 80.0), rng.uniform(185.0, 235.0)])
            cols, rows = _cols(u, u + 0.9, n), _rows(0.0, 2.05, z)
            img[rows, cols] = tone + rng.normal(0.0, 3.0)
            img[_rows(0.0, 2.12, z), _cols(u - 0.06, u, n)] = tone * 0.6
            img[_rows(0.0, 2.12, z), _cols(u + 0.9, u + 0.96, n)] = tone * 0.6
            img[_rows(2.05, 2.12, z), _cols(u - 0.06, u + 0.96, n)] = tone * 0.6
            img[_rows(0.95, 1.05, z), _cols(u + 0.72, u + 0.84, n)] = 255.0 - tone
            u += 0.96
        else:  # a poster or notice board with horizontal bands
            w, z0 = rng.uniform(0.4, 1.3), rng.uniform(0.9, 1.3)
            z1 = z0 + rng.uniform(0.35, 0.9)
            rows, cols = _rows(z0, z1, z), _cols(u, u + w, n)
            bands = rng.uniform(20.0, 245.0, 4)
            k = np.arange(rows.stop - rows.start) * 4 // max(1, rows.stop - rows.start)
            img[rows, cols] = bands[k][:, None]
            u += w
        u += rng.uniform(1.0, 5.0)
    for lamp in np.arange(rng.uniform(0.5, 3.0), length_m - 0.5, rng.uniform(3.0, 6.0)):
        img[_rows(2.3, 2.48, z), _cols(lamp, lamp + rng.uniform(0.3, 0.7), n)] = 248.0
    return np.clip(img, 0, 255).astype(np.uint8)


def obstacle_strip(rng: np.random.Generator, length_m: float, height_m: float) -> np.ndarray:
    """Furniture and boxes: a darker body, vertical edges, a table-top line, a shadowed base."""
    n = int(np.ceil(length_m * ATLAS_PX_PER_M)) + 2
    z = _rows_z(height_m)
    tone = rng.uniform(45.0, 150.0)
    img = np.full((z.size, n), tone) + rng.normal(0.0, 5.0, (z.size, n))
    edges = np.arange(0.0, length_m, rng.uniform(0.3, 0.6))
    img[:, np.clip((edges * ATLAS_PX_PER_M).astype(int), 0, n - 1)] *= 0.55
    top = rng.uniform(0.7, 1.2)
    img[_rows(top, top + 0.06, z)] = min(255.0, tone * 1.8)
    img[_rows(top + 0.06, height_m, z)] *= rng.uniform(0.75, 1.25)
    img[_rows(0.0, 0.1, z)] *= 0.4
    return np.clip(img, 0, 255).astype(np.uint8)


def floor_texture(rng: np.random.Generator, lighting: Lighting, tile_px: int = 16) -> np.ndarray:
    """FLOOR_TILES × FLOOR_TILES tiles of slightly different tone with dark grout; it wraps."""
    tones = lighting.floor_tone * rng.uniform(0.8, 1.2, (FLOOR_TILES, FLOOR_TILES))
    img = np.kron(tones, np.ones((tile_px, tile_px)))
    img[::tile_px, :] *= 0.6
    img[:, ::tile_px] *= 0.6
    img += rng.normal(0.0, 3.0, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def atlas(
    rng: np.random.Generator, strips: tuple[tuple[float, bool], ...], height_m: float
) -> np.ndarray:
    """The texture atlas of `strips` (length in metres, obstacle?), side by side as Layout
    builds it: the same lengths give the same atlas width, whatever the draws."""
    return np.concatenate(
        [
            (obstacle_strip if obstacle else wall_strip)(rng, length, height_m)
            for length, obstacle in strips
        ],
        axis=1,
    )
