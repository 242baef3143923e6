"""Domain randomisation: how one experiment's world looks and how its camera sees it.

Every experiment draws the same number of values whatever factors are on, from a stream of its
own, so switching one factor on leaves the others' draws (and everything else) as they were.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mulvprl.sim.camera import BASE_NOISE_STD, Camera
from mulvprl.sim.options import Randomise
from mulvprl.sim.textures import Lighting, atlas, floor_texture
from mulvprl.sim.world import World


def world_variation(rng: np.random.Generator, r: Randomise) -> tuple[float, np.random.Generator]:
    """(width scale, clutter rng) of one procedural world."""
    u = float(rng.random())
    clutter_rng = np.random.default_rng(int(rng.integers(1 << 62)))
    return 1.0 + r.widths * (2.0 * u - 1.0), clutter_rng


def vary_view(
    world: World, camera: Camera, rng: np.random.Generator, r: Randomise
) -> tuple[World, Camera, dict[str, float | bool]]:
    """The world and camera of one experiment, and the values drawn (for meta.json)."""
    u = rng.random(6)
    light_rng = np.random.default_rng(int(rng.integers(1 << 62)))
    texture_rng = np.random.default_rng(int(rng.integers(1 << 62)))
    look = {
        "exposure": 1.0 + r.brightness * (2.0 * u[0] - 1.0),
        "contrast": 1.0 + r.contrast * (2.0 * u[1] - 1.0),
        "noise_std": BASE_NOISE_STD + r.noise * u[2],
        "altitude": camera.altitude * (1.0 + r.altitude * (2.0 * u[3] - 1.0)),
        "pitch_deg": r.pitch_deg * (2.0 * u[4] - 1.0),
        "motion_blur": r.blur_px * u[5],
    }
    look = {k: round(float(v), 6) for k, v in look.items()}
    camera = dataclasses.replace(camera, **look)
    described: dict[str, float | bool] = dict(look)
    changes: dict = {}
    if r.lighting:
        changes["lighting"] = Lighting.random(light_rng)
    if r.textures and world.strips:
        lighting = changes.get("lighting", world.lighting)
        changes["atlas"] = atlas(texture_rng, world.strips, world.wall_height)
        changes["floor"] = floor_texture(texture_rng, lighting)
    if changes:
        world = dataclasses.replace(world, **changes)
    described.update(textures="atlas" in changes, lighting="lighting" in changes)
    return world, camera, described
