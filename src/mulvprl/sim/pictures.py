"""Pictures that show a user what was generated: top-down maps with flown paths, a contact sheet.

Drawn with OpenCV (a few milliseconds a map): a title band above the drawing, the map, and a
footer with a legend and a scale bar in metres, so that nothing is written over the walls. The
helpers here are shared by the flight pictures (`mulvprl.control.recording`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from mulvprl.sim.world import World

FONT = cv2.FONT_HERSHEY_SIMPLEX
# Hershey scales: 0.55 draws capitals and digits 13-15 px tall, 0.68 about 18 px.
LABEL_SCALE = 0.55
TITLE_SCALE = 0.68
INK = (30, 30, 30)
MUTED = (90, 90, 90)
WALL = (0, 0, 0)
CENTRELINE = (175, 175, 175)
START = (0, 150, 0)
COLLISION = (0, 0, 220)
WHITE = (255, 255, 255)
# Okabe–Ito (colour-blind safe), BGR, without their red and green (collision, start): blue,
# orange, reddish purple, sky blue, dark grey, bluish green, yellow-brown.
PATH_COLOURS = (
    (178, 114, 0),
    (0, 159, 230),
    (167, 121, 204),
    (233, 180, 86),
    (70, 70, 70),
    (115, 158, 0),
    (0, 120, 160),
)
MAP_LONG_SIDE = 720  # px of a map's longer side, unless px_per_m is given
MIN_WIDTH = 600  # a picture is at least this wide, so its title and legend fit
PAD = 10
MARGIN_M = 0.5  # white space around the walls


# --- text -----------------------------------------------------------------------------------


def text_size(text: str, scale: float = LABEL_SCALE, thickness: int = 1) -> tuple[int, int]:
    """(width, height above the baseline) in px of one line."""
    (w, h), _ = cv2.getTextSize(text, FONT, scale, thickness)
    return w, h


def line_height(scale: float = LABEL_SCALE, thickness: int = 1) -> int:
    """Px from one line's top to the next's: capitals, descenders and a gap."""
    (_, h), base = cv2.getTextSize("Ag", FONT, scale, thickness)
    return h + base + max(3, round(6 * scale))


def wrap_text(text: str, width: int, scale: float = LABEL_SCALE, thickness: int = 1) -> list[str]:
    """`text` broken at spaces into lines at most `width` px wide (a word that is wider on its
    own is cut character by character)."""
    lines: list[str] = []
    for word in text.split():
        while text_size(word, scale, thickness)[0] > width and len(word) > 1:
            fitting = (i for i in range(len(word) - 1, 0, -1) if _fits(word[:i], width, scale))
            cut = next(fitting, 1)
            if lines and _fits(f"{lines[-1]} {word[:cut]}", width, scale, thickness):
                lines[-1] += f" {word[:cut]}"
            else:
                lines.append(word[:cut])
            word = word[cut:]
        if lines and _fits(f"{lines[-1]} {word}", width, scale, thickness):
            lines[-1] += f" {word}"
        elif word:
            lines.append(word)
    return lines or [""]


def fit_text(text: str, width: int, scale: float = LABEL_SCALE, thickness: int = 1) -> str:
    """`text`, cut short with "..." where it is wider than `width` px (the size stays readable)."""
    if _fits(text, width, scale, thickness):
        return text
    for end in range(len(text) - 1, 0, -1):
        if _fits(text[:end] + "...", width, scale, thickness):
            return text[:end] + "..."
    return text[:1]


def _fits(text: str, width: int, scale: float, thickness: int = 1) -> bool:
    return text_size(text, scale, thickness)[0] <= width


def put_text(
    img: np.ndarray,
    text: str,
    x: int,
    top: int,
    scale: float = LABEL_SCALE,
    colour: tuple[int, ...] | int = INK,
    thickness: int = 1,
) -> int:
    """Draw one line with its capitals' top at `top`; returns the next line's top."""
    _, h = text_size("A", scale, thickness)
    cv2.putText(img, text, (x, top + h), FONT, scale, colour, thickness, cv2.LINE_AA)
    return top + line_height(scale, thickness)


def text_band(
    lines: Sequence[tuple[str, float, int, tuple[int, int, int]]], width: int
) -> np.ndarray:
    """A white band `width` px wide with each (text, scale, thickness, colour) wrapped to fit."""
    wrapped = [
        (part, scale, thick, colour)
        for text, scale, thick, colour in lines
        for part in wrap_text(text, width - 2 * PAD, scale, thick)
    ]
    height = PAD + sum(line_height(s, t) for _, s, t, _ in wrapped) + 2
    band = np.full((height, width, 3), 255, dtype=np.uint8)
    top = PAD
    for text, scale, thick, colour in wrapped:
        top = put_text(band, text, PAD, top, scale, colour, thick)
    return band


# --- the map --------------------------------------------------------------------------------


@dataclass(frozen=True)
class MapView:
    """World metres → image pixels of a top-down map (x to the right, y up)."""

    lo: np.ndarray
    px_per_m: float
    width: int
    height: int

    @classmethod
    def of(
        cls,
        world: World,
        px_per_m: float | None = None,
        fit: tuple[int, int] = (MAP_LONG_SIDE, MAP_LONG_SIDE),
    ) -> MapView:
        """A view of the walls with MARGIN_M around them: `px_per_m`, or as large as fits `fit`
        (W, H) px."""
        pts = world.segments.reshape(-1, 2)
        lo = pts.min(axis=0) - MARGIN_M
        extent = pts.max(axis=0) + MARGIN_M - lo
        if px_per_m is None:
            px_per_m = float(min(fit[0] / extent[0], fit[1] / extent[1]))
        size = np.maximum(np.floor(extent * px_per_m), 1).astype(int)
        return cls(lo=lo, px_per_m=float(px_per_m), width=int(size[0]), height=int(size[1]))

    def px(self, xy: np.ndarray) -> np.ndarray:
        q = (np.asarray(xy, dtype=np.float64) - self.lo) * self.px_per_m
        return np.stack([q[..., 0], self.height - 1 - q[..., 1]], axis=-1).round().astype(np.int32)

    def point(self, xy: np.ndarray) -> tuple[int, int]:
        x, y = self.px(np.asarray(xy)[:2])
        return int(x), int(y)


def draw_world(world: World, view: MapView) -> np.ndarray:
    """White canvas with the centreline (grey) and the walls and obstacles (black): the start is
    drawn by `draw_start`, after the paths, so that they do not hide it."""
    img = np.full((view.height, view.width, 3), 255, dtype=np.uint8)
    cv2.polylines(img, [view.px(world.centreline)], False, CENTRELINE, 1, cv2.LINE_AA)
    for a, b in view.px(world.segments.reshape(-1, 2, 2)):
        cv2.line(img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), WALL, 2, cv2.LINE_AA)
    return img


def draw_path(
    img: np.ndarray, view: MapView, poses: np.ndarray, colour: tuple[int, int, int], thick: int = 2
) -> None:
    if len(poses):
        cv2.polylines(img, [view.px(np.asarray(poses)[:, :2])], False, colour, thick, cv2.LINE_AA)


def draw_start(img: np.ndarray, at: tuple[int, int], r: int = 6) -> None:
    cv2.circle(img, at, r, START, -1, cv2.LINE_AA)
    cv2.circle(img, at, r, WALL, 1, cv2.LINE_AA)


def draw_end(
    img: np.ndarray, at: tuple[int, int], colour: tuple[int, int, int], r: int = 5
) -> None:
    """Where a flight ended without a collision: a square in its colour."""
    x, y = at
    cv2.rectangle(img, (x - r, y - r), (x + r, y + r), colour, -1)
    cv2.rectangle(img, (x - r, y - r), (x + r, y + r), WALL, 1)


def draw_collision(img: np.ndarray, at: tuple[int, int], r: int = 6) -> None:
    """Where a flight collided: a red cross on a white halo."""
    x, y = at
    for colour, thick in ((WHITE, 5), (COLLISION, 2)):
        cv2.line(img, (x - r, y - r), (x + r, y + r), colour, thick, cv2.LINE_AA)
        cv2.line(img, (x - r, y + r), (x + r, y - r), colour, thick, cv2.LINE_AA)


# --- legend and scale bar -------------------------------------------------------------------

# (kind, colour, label); kind: "line", "thin", "wall", "start", "end", "collision"
LegendItem = tuple[str, tuple[int, int, int], str]
WALL_ITEM: LegendItem = ("wall", WALL, "walls, obstacles")
CENTRELINE_ITEM: LegendItem = ("thin", CENTRELINE, "centreline (free-space route)")
START_ITEM: LegendItem = ("start", START, "start")
COLLISION_ITEM: LegendItem = ("collision", COLLISION, "collision")
SWATCH = 26


def _swatch(img: np.ndarray, kind: str, colour: tuple[int, int, int], x: int, cy: int) -> None:
    mid = (x + SWATCH // 2, cy)
    if kind in ("line", "thin", "wall"):
        thick = {"line": 3, "thin": 1, "wall": 2}[kind]
        cv2.line(img, (x, cy), (x + SWATCH, cy), colour, thick, cv2.LINE_AA)
    elif kind == "start":
        draw_start(img, mid)
    elif kind == "end":
        draw_end(img, mid, colour)
    elif kind == "collision":
        draw_collision(img, mid)


def nice_length(max_m: float) -> float:
    """The longest 1, 2 or 5 × 10^k metres not above `max_m`."""
    magnitude = 10.0 ** math.floor(math.log10(max_m))
    return max(m * magnitude for m in (1, 2, 5) if m * magnitude <= max_m + 1e-9)


def footer(items: Sequence[LegendItem], width: int, px_per_m: float | None) -> np.ndarray:
    """A band with the legend's items flowing left to right (wrapped into rows) and, given the
    map's `px_per_m`, a scale bar in metres at its end."""
    rows_h = line_height() + 6
    boxes: list[tuple[LegendItem | None, int]] = [
        (item, SWATCH + 6 + text_size(item[2])[0] + 18) for item in items
    ]
    if px_per_m:
        bar_m = nice_length(max(0.1, min(0.25 * width, 160) / px_per_m))
        bar_px = round(bar_m * px_per_m)
        bar_label = f"{bar_m:g} m"
        boxes.append((None, bar_px + 8 + text_size(bar_label)[0] + 12))
    placed: list[tuple[LegendItem | None, int, int]] = []
    x, row = PAD, 0
    for item, w in boxes:
        if x + w > width - PAD and x > PAD:
            x, row = PAD, row + 1
        placed.append((item, x, row))
        x += w
    band = np.full((PAD + rows_h * (row + 1) + 4, width, 3), 255, dtype=np.uint8)
    for item, x, r in placed:
        cy = PAD + r * rows_h + rows_h // 2 - 2
        if item is None:
            cv2.line(band, (x, cy), (x + bar_px, cy), INK, 2)
            for end in (x, x + bar_px):
                cv2.line(band, (end, cy - 5), (end, cy + 5), INK, 2)
            put_text(band, bar_label, x + bar_px + 8, cy - text_size("A")[1] // 2, colour=INK)
            continue
        kind, colour, text = item
        _swatch(band, kind, colour, x, cy)
        put_text(band, text, x + SWATCH + 6, cy - text_size("A")[1] // 2, colour=INK)
    return band


def compose(
    header: np.ndarray, body: np.ndarray, below: Sequence[np.ndarray] = (), width: int = 0
) -> np.ndarray:
    """header / body (centred) / below, stacked on white at a common width."""
    width = max(width, header.shape[1], body.shape[1], *(b.shape[1] for b in below))

    def padded(part: np.ndarray) -> np.ndarray:
        out = np.full((part.shape[0], width, 3), 255, dtype=np.uint8)
        x = (width - part.shape[1]) // 2
        out[:, x : x + part.shape[1]] = part
        return out

    rule = np.full((1, width, 3), 225, dtype=np.uint8)
    return np.vstack([padded(header), rule, padded(body), rule, *map(padded, below)])


def picture_width(view: MapView) -> int:
    return max(MIN_WIDTH, view.width + 2 * PAD)


def draw_map(
    world: World,
    paths: list[np.ndarray],
    collision_paths: Sequence[np.ndarray] = (),
    px_per_m: float | None = None,
    title: str | None = None,
) -> np.ndarray:
    """BGR top-down map of a recording: steering flights in colours, collision flights red with
    a cross where each ended; a title band above the map (the world and the flight counts), a
    legend and a scale bar below. `px_per_m` None: the map's longer side is MAP_LONG_SIDE px."""
    view = MapView.of(world, px_per_m)
    img = draw_world(world, view)
    for i, path in enumerate(paths):
        draw_path(img, view, path, PATH_COLOURS[i % len(PATH_COLOURS)], 2)
    for path in collision_paths:
        if len(path):
            draw_path(img, view, path, COLLISION, 1)
            draw_collision(img, view.point(path[-1, :2]), r=4)
    draw_start(img, view.point(world.start.xy))
    width = picture_width(view)
    counts = f"{_count(len(paths), 'steering flight')}, "
    counts += _count(len(collision_paths), "collision flight")
    header = text_band(
        [
            (title or f"{world.name}: recorded flights", TITLE_SCALE, 2, INK),
            (f"{counts}; top-down, {view.px_per_m:.0f} px per metre", LABEL_SCALE, 1, MUTED),
        ],
        width,
    )
    items: list[LegendItem] = [
        ("line", PATH_COLOURS[0], "steering flight (one colour each)"),
        ("thin", COLLISION, "collision flight"),
        ("collision", COLLISION, "its end"),
        START_ITEM,
        WALL_ITEM,
        CENTRELINE_ITEM,
    ]
    return compose(header, img, [footer(items, width, view.px_per_m)], width)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def contact_sheet(
    frames: list[np.ndarray], captions: list[str], columns: int = 6, min_cell: int = 160
) -> np.ndarray:
    """Greyscale frames in a grid, each with its caption in a strip below it, wrapped (and for a
    long word shrunk) to the cell's width; frames narrower than `min_cell` px are enlarged."""
    h, w = frames[0].shape[:2]
    zoom = max(1, math.ceil(min_cell / w))
    cw, ch = w * zoom, h * zoom
    columns = max(1, min(columns, len(frames)))
    rows = -(-len(frames) // columns)
    scale = 0.45
    inner = cw - 8
    wrapped = [wrap_text(text, inner, scale) for text in captions]
    strip = 6 + line_height(scale) * max(len(lines) for lines in wrapped)
    sheet = np.full((rows * (ch + strip), columns * cw), 255, dtype=np.uint8)
    for i, (frame, lines) in enumerate(zip(frames, wrapped, strict=True)):
        r, c = divmod(i, columns)
        y, x = r * (ch + strip), c * cw
        grey = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        sheet[y : y + ch, x : x + cw] = cv2.resize(grey, (cw, ch), interpolation=cv2.INTER_NEAREST)
        top = y + ch + 4
        for line in lines:
            top = put_text(sheet, line, x + 4, top, scale, 0)
        if c:
            sheet[y : y + ch + strip, x] = 200  # a thin rule between the columns
    return sheet
