"""Ray-cast first-person greyscale camera: one ray per image column, walls textured from the atlas.

The horizontal field of view is fixed, so any width × height shows the same scene (square
pixels; the vertical field of view follows from the aspect ratio).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from mulvprl.errors import MulvprlError
from mulvprl.sim.dynamics import Pose
from mulvprl.sim.world import World

BASE_NOISE_STD = 2.0  # grey levels: the recorder's camera without randomisation


@dataclass(eq=False)
class Camera:
    """Pinhole camera at `altitude` metres looking along the drone's heading.

    `noise_std` is the std of additive Gaussian sensor noise (grey levels), `motion_blur` the
    length in pixels (at 324 columns, scaled with the width) of a horizontal box blur. Both
    apply only when `render` gets an rng, so noise-free renders stay reproducible.
    `pitch_deg` tilts the view up (+) or down by shifting the horizon (the ray caster's y-shear,
    close to a true pitch for small angles); `exposure` scales the grey levels and `contrast`
    stretches them about mid-grey, before blur and noise.
    """

    width: int = 324
    height: int = 244
    fov_deg: float = 80.0
    altitude: float = 0.7
    noise_std: float = 0.0
    motion_blur: float = 0.0
    pitch_deg: float = 0.0
    exposure: float = 1.0
    contrast: float = 1.0
    _focal: float = field(init=False, repr=False)
    _off: np.ndarray = field(init=False, repr=False)
    _tan: np.ndarray = field(init=False, repr=False)
    _dr: np.ndarray = field(init=False, repr=False)
    _map_x: np.ndarray = field(init=False, repr=False)
    _horizon: int = field(init=False, repr=False)
    _cos: np.ndarray = field(init=False, repr=False)
    _depth: np.ndarray = field(init=False, repr=False)
    _ceil_depth: np.ndarray = field(init=False, repr=False)
    _noise: np.ndarray | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        if self.width < 8 or self.height < 8:
            raise MulvprlError(f"camera size {self.width}x{self.height}: expected at least 8x8")
        if not 10.0 <= self.fov_deg <= 170.0:
            raise MulvprlError(f"camera fov_deg={self.fov_deg}: expected 10..170 degrees")
        if self.altitude <= 0.0:
            raise MulvprlError(f"camera altitude={self.altitude}: expected > 0 metres")
        if abs(self.pitch_deg) > 30.0:
            raise MulvprlError(f"camera pitch_deg={self.pitch_deg}: expected -30..30 degrees")
        self._focal = (self.width / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)
        self._tan = (self.width / 2.0 - (np.arange(self.width) + 0.5)) / self._focal  # + = left
        self._off = np.arctan(self._tan)
        rows = np.arange(self.height) + 0.5 - self.height / 2.0
        if self.pitch_deg:  # nose up: the horizon moves down the image
            rows = rows - self._focal * math.tan(math.radians(self.pitch_deg))
        self._dr = rows.astype(np.float32)
        self._horizon = int(np.searchsorted(self._dr, 0.0, side="right"))
        self._cos = np.cos(self._off)
        below, above = self._dr[self._horizon :], -self._dr[: self._horizon]
        self._depth = (self._focal * self.altitude / below).astype(np.float32)
        self._ceil_depth = self._focal / above  # × (wall height − altitude) at render time
        self._map_x = np.broadcast_to(
            np.arange(self.width, dtype=np.float32), (self.height, self.width)
        ).copy()

    @property
    def focal(self) -> float:
        """Focal length in pixels."""
        return self._focal

    def column_angles(self, yaw: float) -> np.ndarray:
        """World direction (rad) of the ray through each column, left column first."""
        return yaw + self._off

    def render(
        self, world: World, pose: Pose, rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """The (height, width) uint8 greyscale view from `pose`."""
        f, h, light = self._focal, self.altitude, world.lighting
        angles = self.column_angles(pose.yaw)
        dist, seg, frac = world.cast(pose.xy, angles)
        perp = np.maximum(dist * self._cos, 1e-3).astype(np.float32)

        # walls: gather one atlas column per image column, shade it, stretch it to the screen
        u = world.seg_u[seg] + frac * world.seg_len[seg]
        col = np.clip((u * world.atlas_px_per_m).astype(np.intp), 0, world.atlas.shape[1] - 1)
        incidence = np.abs(
            np.cos(angles) * world.seg_dir[seg, 1] - np.sin(angles) * world.seg_dir[seg, 0]
        )
        shade = light.gain * (light.ambient + (1.0 - light.ambient) * incidence)
        shade = shade / (1.0 + light.falloff * dist)
        strip = np.minimum(world.atlas[:, col] * shade, 255.0).astype(np.uint8)
        ppm = world.atlas_px_per_m
        map_y = np.outer(self._dr, perp * np.float32(ppm / f))
        map_y += np.float32((world.wall_height - h) * ppm - 0.5)
        wall = cv2.remap(
            strip,
            self._map_x,
            map_y,
            interpolation=cv2.INTER_NEAREST,
            borderMode=cv2.BORDER_REPLICATE,
        )
        # a pixel shows the wall where its height lies between floor and ceiling
        is_wall = cv2.inRange(map_y, -0.5, world.atlas.shape[0] - 0.5)

        # floor: texture looked up at the world point below each pixel; ceiling: a shaded gradient
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        k = world.floor.shape[0] / world.floor_period
        fx = np.outer(self._depth * np.float32(k), (c - s * self._tan).astype(np.float32))
        fx += np.float32(k * pose.x)
        fy = np.outer(self._depth * np.float32(k), (s + c * self._tan).astype(np.float32))
        fy += np.float32(k * pose.y)
        floor = cv2.remap(
            world.floor, fx, fy, interpolation=cv2.INTER_NEAREST, borderMode=cv2.BORDER_WRAP
        )
        floor_shade = np.minimum(255.0, 255.0 * light.gain / (1.0 + light.falloff * self._depth))
        floor_shade = np.ascontiguousarray(
            np.broadcast_to(floor_shade.astype(np.uint8)[:, None], floor.shape)
        )
        ceiling = (
            light.ceiling_tone
            * light.gain
            / (1.0 + light.falloff * self._ceil_depth * (world.wall_height - h))
        )
        image = np.empty((self.height, self.width), dtype=np.uint8)
        image[: self._horizon] = np.minimum(ceiling, 255.0).astype(np.uint8)[:, None]
        image[self._horizon :] = cv2.multiply(floor, floor_shade, scale=1.0 / 255.0)
        cv2.copyTo(wall, is_wall, image)
        if self.exposure != 1.0 or self.contrast != 1.0:
            gain = self.exposure * self.contrast
            image = cv2.addWeighted(image, gain, image, 0.0, 128.0 * (1.0 - self.contrast))

        if rng is not None:
            blur = round(self.motion_blur * self.width / 324.0)
            if blur >= 2:
                image = cv2.blur(image, (blur, 1))
            if self.noise_std > 0.0:
                image = self._add_noise(image, rng)
        return image

    def _add_noise(self, image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Sensor noise from a random window of a fixed noise field: cheap and reproducible."""
        if self._noise is None:
            field_rng = np.random.default_rng(12345)
            self._noise = field_rng.normal(0.0, self.noise_std, (2 * self.height, 2 * self.width))
            self._noise = self._noise.round().astype(np.int16)
        y, x = rng.integers(0, self.height), rng.integers(0, self.width)
        noisy = image + self._noise[y : y + self.height, x : x + self.width]
        return np.clip(noisy, 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class CameraOptions:
    """The camera a policy flies with (`camera.*` of mulvprl-fly): `width` × `height` (None: the
    policy's training frame size) and the recorder's sensor noise, so that flights see frames as
    the training data were recorded."""

    width: int | None = None
    height: int | None = None
    noise_std: float = BASE_NOISE_STD

    def camera(self, native: tuple[int, int]) -> Camera:
        """The camera, at `native` (W, H) where no size is set."""
        width = int(self.width or native[0])
        height = int(self.height or native[1])
        return Camera(width=width, height=height, noise_std=float(self.noise_std))
