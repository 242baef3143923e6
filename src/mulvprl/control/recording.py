"""What a flight or a video run leaves for a person to look at: a map of the path, videos."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

import cv2
import numpy as np

from mulvprl.control.controller import Command
from mulvprl.control.flight import SUCCESSES, FlightRecord
from mulvprl.control.streaming import Prediction
from mulvprl.errors import MulvprlError
from mulvprl.sim import World
from mulvprl.sim.pictures import (
    CENTRELINE_ITEM,
    COLLISION_ITEM,
    INK,
    LABEL_SCALE,
    MUTED,
    PATH_COLOURS,
    START_ITEM,
    TITLE_SCALE,
    WALL_ITEM,
    LegendItem,
    MapView,
    compose,
    draw_collision,
    draw_end,
    draw_path,
    draw_start,
    draw_world,
    fit_text,
    footer,
    line_height,
    picture_width,
    put_text,
    text_band,
    text_size,
)

VIDEO_SUFFIXES = (".mp4", ".avi", ".gif")


def draw_flight(
    world: World, record: FlightRecord, system: str | None = None, px_per_m: float | None = None
) -> np.ndarray:
    """Top-down BGR map of one flight: a title band (system, world, outcome, path length, time,
    progress), the map with the flown path, the start and where it ended (a cross where it
    collided), then a legend and a scale bar in metres. `px_per_m` None: MAP_LONG_SIDE px."""
    view = MapView.of(world, px_per_m)
    img = draw_world(world, view)
    colour = PATH_COLOURS[0]
    draw_path(img, view, record.poses, colour, 2)
    draw_start(img, view.point(world.start.xy))
    end_item = _draw_outcome(img, view, record, colour)
    width = picture_width(view)
    who = system or "flight"
    seed = "" if record.seed is None else f", seed {record.seed}"
    goal = record.world_length_m if record.goal_m is None else record.goal_m
    header = text_band(
        [
            (f"{who} in {record.world}: {record.outcome}", TITLE_SCALE, 2, INK),
            (
                f"path {record.path_length_m:.1f} m in {record.time_s:.1f} s"
                f" ({record.mean_speed:.2f} m/s), progress {record.progress_m:.1f} of "
                f"{goal:.1f} m ({record.progress_fraction:.0%}){seed}",
                LABEL_SCALE,
                1,
                MUTED,
            ),
        ],
        width,
    )
    items = [("line", colour, "flown path"), START_ITEM, end_item, WALL_ITEM, CENTRELINE_ITEM]
    return compose(header, img, [footer(items, width, view.px_per_m)], width)


def _draw_outcome(
    img: np.ndarray, view: MapView, record: FlightRecord, colour: tuple[int, int, int]
) -> LegendItem:
    """Mark where the flight ended; its legend entry."""
    if not len(record.poses):
        return ("end", colour, "end")
    at = view.point(record.poses[-1, :2])
    if record.outcome == "collision":
        draw_collision(img, at)
        return COLLISION_ITEM
    draw_end(img, at, colour)
    return ("end", colour, f"end ({record.outcome})")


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
    system: str | None = None,
    suite: str | None = None,
    cell: tuple[int, int] = (420, 340),
    columns: int = 4,
) -> np.ndarray:
    """One BGR picture of a suite: a title (system, suite, success over all flights) with a
    legend of the flight seeds' colours, then a grid with per world its name, its map with every
    flight's path in its seed's colour (a red cross where it collided, a square where it ended
    otherwise) and per seed its outcome below; each grid cell is `cell` (W, H) px."""
    width, height = cell
    seeds = [r.seed for r in records[0]] if records else []
    most = max((len(flown) for flown in records), default=0)
    colours = [PATH_COLOURS[i % len(PATH_COLOURS)] for i in range(most)]
    label_h = line_height()
    tiles = []
    for world, flown in zip(worlds, records, strict=True):
        name = fit_text(f"{world.name} ({sum(r.success for r in flown)}/{len(flown)})", width - 8)
        outcomes = [
            (f"{_seed_name(r.seed)}: {r.outcome}, {r.progress_fraction:.0%}", colour)
            for r, colour in zip(flown, colours, strict=False)
        ]
        below = _flowed(outcomes, width - 8)
        map_h = height - label_h - 8 - len(below) * label_h - 6
        view = MapView.of(world, fit=(width - 8, max(map_h, 20)))
        img = draw_world(world, view)
        for i, (r, colour) in enumerate(zip(flown, colours, strict=False)):
            # the first seed's path widest, so that paths flown alike show as stripes
            draw_path(img, view, r.poses, colour, 2 + 2 * max(0, min(len(flown), 4) - 1 - i))
        draw_start(img, view.point(world.start.xy), r=5)
        for r, colour in zip(flown, colours, strict=False):
            if len(r.poses):
                at = view.point(r.poses[-1, :2])
                if r.outcome == "collision":
                    draw_collision(img, at, 5)
                else:
                    draw_end(img, at, colour, 4)
        tile = np.full((height, width, 3), 255, dtype=np.uint8)
        top = put_text(tile, name, 4, 5, colour=INK, thickness=1)
        x = (width - view.width) // 2
        tile[top : top + view.height, x : x + view.width] = img
        top += max(map_h, view.height) + 4
        for line in below:
            left = 4
            for text, colour in line:
                put_text(tile, text, left, top, colour=_darker(colour))
                left += text_size(text)[0] + 14
            top += label_h
        cv2.rectangle(tile, (0, 0), (width - 1, height - 1), (200, 200, 200), 1)
        tiles.append(tile)
    columns = max(1, min(columns, len(tiles)))
    blank = np.full((height, width, 3), 255, dtype=np.uint8)
    tiles += [blank] * (-len(tiles) % columns)
    grid = np.vstack([np.hstack(tiles[i : i + columns]) for i in range(0, len(tiles), columns)])
    flights = [r for flown in records for r in flown]
    wins = sum(r.success for r in flights)
    rate = f"{wins / len(flights):.0%}" if flights else "–"
    title = f"{system or 'flights'} on {suite or 'the suite'}: success {rate}"
    detail = (
        f"{wins} of {len(flights)} flights succeeded ({', '.join(SUCCESSES)}); "
        f"{len(worlds)} worlds x {len(seeds)} flight seeds. Per world: (successes/flights); "
        "per seed: outcome, share of the way flown"
    )
    header = text_band(
        [(title, TITLE_SCALE, 2, INK), (detail, LABEL_SCALE, 1, MUTED)], grid.shape[1]
    )
    items: list[LegendItem] = [
        ("line", colour, f"path, {_seed_name(seed)}")
        for seed, colour in zip(seeds, colours, strict=False)
    ]
    items += [("end", PATH_COLOURS[0], "end"), COLLISION_ITEM, START_ITEM, WALL_ITEM]
    legend = footer(items, grid.shape[1], px_per_m=None)
    return np.vstack([header, legend, grid])


def _seed_name(seed: int | None) -> str:
    return "seed ?" if seed is None else f"seed {seed}"


def _darker(colour: tuple[int, int, int]) -> tuple[int, int, int]:
    """A path colour dark enough for text on white."""
    return tuple(int(c * 0.75) for c in colour)  # type: ignore[return-value]


def _flowed(
    items: Sequence[tuple[str, tuple[int, int, int]]], width: int
) -> list[list[tuple[str, tuple[int, int, int]]]]:
    """(text, colour) items left to right in lines at most `width` px wide."""
    lines: list[list[tuple[str, tuple[int, int, int]]]] = []
    used = width
    for text, colour in items:
        text = fit_text(text, width)
        w = text_size(text)[0] + 14
        if used + w > width + 14:
            lines.append([])
            used = 0
        lines[-1].append((text, colour))
        used += w
    return lines
