"""What a flight or a video run leaves for a person to look at: a map of the path, videos."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

import cv2
import numpy as np

from mulvprl.control.controller import Command
from mulvprl.control.flight import FlightRecord
from mulvprl.control.streaming import Prediction
from mulvprl.errors import MulvprlError
from mulvprl.sim import World
from mulvprl.sim.pictures import draw_map

VIDEO_SUFFIXES = (".mp4", ".avi", ".gif")


def draw_flight(world: World, record: FlightRecord, px_per_m: float = 25.0) -> np.ndarray:
    """Top-down BGR map of the flown path (red, with a dot where it collided) and its numbers."""
    crashed = [record.poses] if record.outcome == "collision" else []
    image = draw_map(world, [] if crashed else [record.poses], crashed, px_per_m=px_per_m)
    text = (
        f"{record.outcome}: {record.path_length_m:.1f} m in {record.time_s:.0f} s, "
        f"progress {record.progress_m:.1f}/{record.world_length_m:.1f} m"
    )
    cv2.putText(image, text, (8, 40), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return image


def annotate_frame(
    frame: np.ndarray, prediction: Prediction, command: Command | None = None, scale: int = 2
) -> np.ndarray:
    """The frame (enlarged) with a steering bar (+ = left), p_coll, and the command if given."""
    h, w = frame.shape[:2]
    grey = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    image = cv2.cvtColor(
        cv2.resize(grey, (w * scale, h * scale), interpolation=cv2.INTER_NEAREST),
        cv2.COLOR_GRAY2BGR,
    )
    W, H = image.shape[1], image.shape[0]
    centre = W // 2
    tip = int(centre - np.clip(prediction.steer, -1.0, 1.0) * (W // 2 - 4))
    cv2.rectangle(image, (min(centre, tip), H - 14), (max(centre, tip), H - 4), (0, 200, 0), -1)
    cv2.line(image, (centre, H - 18), (centre, H), (255, 255, 255), 1)
    lines = [f"steer {prediction.steer:+.2f}"]
    if prediction.coll_prob is not None:
        p = prediction.coll_prob
        colour = (0, 0, 230) if p >= 0.5 else (0, 180, 255) if p >= 0.25 else (0, 200, 0)
        cv2.rectangle(image, (W - 12, int(H - 20 - p * (H - 40))), (W - 4, H - 20), colour, -1)
        lines.append(f"p_coll {p:.2f}")
    if command is not None:
        lines.append(
            f"v {command.forward_speed:.2f} m/s  w {np.degrees(command.yaw_rate):+.0f} deg/s"
        )
    for i, line in enumerate(lines):
        cv2.putText(
            image,
            line,
            (4, 14 + 14 * i),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (0, 255, 255),
            1,
            cv2.LINE_AA,
        )
    return image


class VideoWriter:
    """MP4/AVI through OpenCV's VideoWriter, or an animated GIF (every `gif_every`-th frame)."""

    def __init__(self, path: Path, fps: float = 10.0, gif_every: int = 2) -> None:
        self.path, self.fps, self.gif_every = Path(path), fps, max(1, gif_every)
        if self.path.suffix.lower() not in VIDEO_SUFFIXES:
            raise MulvprlError(f"{self.path}: expected a video file ending in {VIDEO_SUFFIXES}")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer: cv2.VideoWriter | None = None
        self._gif: list[np.ndarray] = []
        self._count = 0

    def write(self, image: np.ndarray) -> None:
        """Append one BGR frame; all frames must share the first frame's size."""
        self._count += 1
        if self.path.suffix.lower() == ".gif":
            if (self._count - 1) % self.gif_every == 0:
                self._gif.append(image)
            return
        if self._writer is None:
            fourcc = cv2.VideoWriter_fourcc(*("mp4v" if self.path.suffix == ".mp4" else "MJPG"))
            size = (image.shape[1], image.shape[0])
            self._writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, size)
            if not self._writer.isOpened():
                raise MulvprlError(f"{self.path}: OpenCV cannot write this video format here")
        self._writer.write(image)

    def close(self) -> None:
        """Finish the file (GIF frames are encoded here)."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        if self._gif:
            if not cv2.imwritemulti(str(self.path), self._gif):
                raise MulvprlError(f"{self.path}: OpenCV could not write the GIF")
            self._gif = []

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def draw_suite(
    worlds: Sequence[World],
    records: Sequence[Sequence[FlightRecord]],
    cell: tuple[int, int] = (420, 320),
    columns: int = 6,
) -> np.ndarray:
    """One BGR picture of a suite: per world its map (named in the corner) with every flight's
    path (red where it collided) and their outcomes below, drawn to fit a `cell` (W, H) of a
    grid."""
    width, height = cell
    tiles = []
    for world, flown in zip(worlds, records, strict=True):
        crashed = [r.poses for r in flown if r.outcome == "collision"]
        paths = [r.poses for r in flown if r.outcome != "collision"]
        extent = np.ptp(world.segments.reshape(-1, 2), axis=0) + 1.0  # draw_map's 0.5 m margins
        px_per_m = min(width / extent[0], (height - 22) / extent[1])
        image = draw_map(world, paths, crashed, px_per_m=px_per_m)[: height - 22, :width]
        tile = np.full((height, width, 3), 255, dtype=np.uint8)
        tile[: image.shape[0], : image.shape[1]] = image
        outcomes = ", ".join(r.outcome for r in flown)
        cv2.putText(
            tile,
            outcomes[:64],
            (4, height - 7),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (0, 0, 0),
            1,
            cv2.LINE_AA,
        )
        cv2.rectangle(tile, (0, 0), (width - 1, height - 1), (200, 200, 200), 1)
        tiles.append(tile)
    columns = max(1, min(columns, len(tiles)))
    blank = np.full((height, width, 3), 255, dtype=np.uint8)
    tiles += [blank] * (-len(tiles) % columns)
    rows = [np.hstack(tiles[i : i + columns]) for i in range(0, len(tiles), columns)]
    return np.vstack(rows)
