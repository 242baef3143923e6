"""Every option that changes what the recorder writes, validated, and the cache key they make.

A simulator dataset is reused across runs (`data=sim` records it on first use), so its folder name
carries a short hash of all of these options and the dataset holds them in `recording.json`: a
dataset recorded with other options is never silently taken for the one asked for.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from mulvprl.errors import MulvprlError
from mulvprl.sim.expert import TIE_BREAKS
from mulvprl.sim.flights import COLLISION_THRESHOLD, OPEN_START, TTC_S, CollisionRule
from mulvprl.sim.free_space import CAMERA_FOV_DEG, FREE_SPACE_M, FreeSpaceLabels
from mulvprl.sim.worlds import WORLD_MIX
from mulvprl.tasks import SPLITS, TESTING

RECORDING_FILE = "recording.json"
SCALE_NAMES = ("tiny", "small", "paper")
IMAGE_FORMATS = ("jpg", "png")
COLLISION_LABELS = ("distance", "ttc")
MAX_FREE_SPACE_HEADINGS = 64


@dataclass(frozen=True)
class Randomise:
    """Domain randomisation, factor by factor; every factor off (0 / false) is today's data.

    Per experiment (drawn from the recorder's own stream, so one seed gives one dataset):
    `textures` re-draws walls, obstacles and floor on the same geometry, `lighting` draws a fresh
    `Lighting`, `brightness`/`contrast` scale the camera's exposure and contrast by U(1−b, 1+b),
    `noise` raises the sensor-noise std to U(2, 2 + noise) grey levels, `altitude` scales the
    camera height by U(1−a, 1+a), `pitch_deg` tilts it by U(−p, p) degrees, `blur_px` adds a
    horizontal motion blur of U(0, b) pixels (at 324 columns). Per procedural world: `widths`
    scales corridor widths and office sizes by U(1−w, 1+w), `clutter` is the chance that each
    straight corridor piece (each office wall) gets a box against a wall.
    """

    textures: bool = False
    lighting: bool = False
    brightness: float = 0.0
    contrast: float = 0.0
    noise: float = 0.0
    altitude: float = 0.0
    pitch_deg: float = 0.0
    blur_px: float = 0.0
    widths: float = 0.0
    clutter: float = 0.0

    @property
    def per_experiment(self) -> bool:
        looks = (self.textures, self.lighting, self.brightness, self.contrast, self.noise)
        return any((*looks, self.altitude, self.pitch_deg, self.blur_px))

    @property
    def per_world(self) -> bool:
        return bool(self.widths or self.clutter)


# `randomise: true`: every factor at a moderate strength.
RANDOMISE_ALL = Randomise(
    textures=True,
    lighting=True,
    brightness=0.3,
    contrast=0.3,
    noise=4.0,
    altitude=0.15,
    pitch_deg=4.0,
    blur_px=3.0,
    widths=0.2,
    clutter=0.4,
)
_LIMITS = {  # inclusive ranges of the numeric factors
    "brightness": (0.0, 0.9),
    "contrast": (0.0, 0.9),
    "noise": (0.0, 30.0),
    "altitude": (0.0, 0.5),
    "pitch_deg": (0.0, 15.0),
    "blur_px": (0.0, 20.0),
    "widths": (0.0, 0.5),
    "clutter": (0.0, 1.0),
}


@dataclass(frozen=True)
class RecorderOptions:
    """What `record_dataset` records; equal options → byte-identical datasets.

    `collision_label`: `distance` labels 1 where what lies ahead is nearer than
    `collision_threshold_m`; `ttc` where the time to contact, distance ahead / forward speed, is
    under `ttc_s` — at the frame's recorded speed, or at `flight_speed_mps` when set.
    `free_view_share` of the collision experiments are expert flights along the free space,
    labelled by the same rule. `world_mix` gives the shares of corridor, rooms and office among
    the procedural worlds. `recovery_share` of the steering experiments start facing a wall or
    obstacle instead of near the centreline, so that the steering labels cover the states in
    front of walls that a policy meets and the expert's flights never visit. The collision
    flights that start in open space (the scale's share of them) start `open_start_m` metres
    from what they fly at. `free_view_share`, `randomise`, `world_mix`, `recovery_share` and
    `open_start_m` vary the splits in `apply_to` only (by default not `testing`, whose frames
    stay the benchmark's); the label rule holds in every split.

    `expert_tie_break`: `none` steers as the expert always has; `free_space` turns it, where the
    way ahead is blocked, to the freer side (else to the left) instead of the route's side, which
    the camera does not see (`ExpertPilot`). `free_space_headings` > 0 writes, beside every
    experiment's label file, `free_space.txt`: per frame the free distance along that many yaw
    offsets spread over `free_space_span_deg` and whether it exceeds `free_space_m`
    (`FreeSpaceLabels`). Both hold in every split, as label rules do.
    """

    scale: str = "small"
    seed: int = 0
    width: int = 324
    height: int = 244
    image_format: str = "jpg"
    collision_label: str = "distance"
    collision_threshold_m: float = COLLISION_THRESHOLD
    ttc_s: float = TTC_S
    flight_speed_mps: float | None = None
    # 0.3 since the held-out suite's lever screen (docs/experiments/): without free views the
    # models read long free views as collisions and halted. LEGACY_OPTIONS records without them.
    free_view_share: float = 0.3
    randomise: Randomise = field(default_factory=Randomise)
    apply_to: tuple[str, ...] = tuple(s for s in SPLITS if s != TESTING)
    world_mix: tuple[float, float, float] = WORLD_MIX
    recovery_share: float = 0.0
    open_start_m: tuple[float, float] = OPEN_START
    expert_tie_break: str = "none"
    free_space_headings: int = 0
    free_space_span_deg: float = CAMERA_FOV_DEG
    free_space_m: float = FREE_SPACE_M

    @classmethod
    def from_mapping(
        cls, values: Mapping[str, Any], where: str = "", defaults: RecorderOptions | None = None
    ) -> RecorderOptions:
        """Options from a plain mapping (a config node); unknown keys and bad values are user
        errors naming `where` + the key. Missing keys take `defaults`' values (the class's own
        defaults where None)."""
        known = {f.name for f in fields(cls)}
        for key in values:
            if key not in known:
                expected = ", ".join(sorted(known))
                raise MulvprlError(f"{where}{key}: not a recorder option; expected {expected}")
        v = {**asdict(defaults or cls()), **values}
        options = cls(
            scale=_choice(v, "scale", SCALE_NAMES, where),
            seed=_integer(v, "seed", 0, where),
            width=_integer(v, "width", 8, where),
            height=_integer(v, "height", 8, where),
            image_format=_choice(v, "image_format", IMAGE_FORMATS, where),
            collision_label=_choice(v, "collision_label", COLLISION_LABELS, where),
            collision_threshold_m=_number(v, "collision_threshold_m", (1e-3, 10.0), where),
            ttc_s=_number(v, "ttc_s", (1e-3, 60.0), where),
            flight_speed_mps=_optional_number(v, "flight_speed_mps", (1e-3, 10.0), where),
            free_view_share=_number(v, "free_view_share", (0.0, 1.0), where),
            randomise=_randomise(v.get("randomise", False), f"{where}randomise"),
            apply_to=_splits(v, "apply_to", where),
            world_mix=_mix(v, "world_mix", where),
            recovery_share=_number(v, "recovery_share", (0.0, 1.0), where),
            open_start_m=_interval(v, "open_start_m", (0.5, 20.0), where),
            expert_tie_break=_choice(v, "expert_tie_break", TIE_BREAKS, where),
            free_space_headings=_integer(
                v, "free_space_headings", 0, where, high=MAX_FREE_SPACE_HEADINGS
            ),
            free_space_span_deg=_number(v, "free_space_span_deg", (1.0, 360.0), where),
            free_space_m=_number(v, "free_space_m", (0.05, 50.0), where),
        )
        return options

    def as_dict(self) -> dict[str, Any]:
        """Every option, JSON-ready (what `recording.json` holds and the key hashes)."""
        d = asdict(self)
        d["apply_to"] = list(self.apply_to)
        d["world_mix"] = list(self.world_mix)
        d["open_start_m"] = list(self.open_start_m)
        stated = FREE_SPACE_PARAMETERS if self.free_space_headings else ()
        for key, default in LATER_OPTIONS.items():  # so that earlier datasets keep their keys
            same = d[key] == (list(default) if isinstance(default, tuple) else default)
            if same and key not in stated:
                del d[key]
        return d

    @property
    def key(self) -> str:
        """8 hex digits of a hash of every option: another option, another key."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:8]

    @property
    def folder_name(self) -> str:
        """`<scale>-s<seed>-<W>x<H>-<key>`: readable, and unique to the options."""
        return f"{self.scale}-s{self.seed}-{self.width}x{self.height}-{self.key}"

    @property
    def free_space(self) -> FreeSpaceLabels | None:
        """The free-space labels a dataset recorded with these options holds (None: none)."""
        if not self.free_space_headings:
            return None
        return FreeSpaceLabels(
            self.free_space_headings, self.free_space_span_deg, self.free_space_m
        )

    @property
    def collision_rule(self) -> CollisionRule:
        """The rule a dataset recorded with these options labels its collision frames by."""
        return CollisionRule(
            kind=self.collision_label,
            threshold_m=self.collision_threshold_m,
            ttc_s=self.ttc_s,
            speed_mps=self.flight_speed_mps,
        )

    def changes(self) -> dict[str, Any]:
        """The levers (flattened, `randomise.<factor>`) that differ from the recorder before it
        had options (`LEGACY_OPTIONS`); scale, seed, size and image format, which every dataset
        names, left out."""
        diff = differences(LEGACY_OPTIONS.as_dict(), self.as_dict(), keep="new")
        named = ("scale", "seed", "width", "height", "image_format")
        return {k: v for k, v in diff.items() if k not in named}


# What the recorder recorded before it had options (no free views), and so what a dataset
# without recording.json holds: the baseline of `changes()` and `check_recording`, kept apart
# from today's defaults so that such datasets are not read as free-view data.
LEGACY_OPTIONS = RecorderOptions(free_view_share=0.0)

# Options added after datasets were keyed by their options: left out of the key (and of
# recording.json) at their default, so that every earlier dataset keeps its folder.
LATER_OPTIONS: dict[str, Any] = {
    "world_mix": WORLD_MIX,
    "recovery_share": 0.0,
    "open_start_m": OPEN_START,
    "expert_tie_break": "none",
    "free_space_headings": 0,
    "free_space_span_deg": CAMERA_FOV_DEG,
    "free_space_m": FREE_SPACE_M,
}
# How free-space labels are made: stated whenever a dataset holds them.
FREE_SPACE_PARAMETERS = ("free_space_span_deg", "free_space_m")


def differences(old: Mapping, new: Mapping, keep: str = "both") -> dict[str, Any]:
    """Flattened keys whose values differ: {key: (old, new)}, or just the new value."""
    flat_old, flat_new = _flatten(old), _flatten(new)
    out: dict[str, Any] = {}
    for key in sorted(flat_old.keys() | flat_new.keys()):
        a, b = flat_old.get(key, "<absent>"), flat_new.get(key, "<absent>")
        if a != b:
            out[key] = b if keep == "new" else (a, b)
    return out


def write_recording(root: Path, options: RecorderOptions, summary: Mapping[str, Any]) -> None:
    """ROOT/recording.json: the options, their key, and what was recorded per split."""
    record = {"key": options.key, "options": options.as_dict(), "splits": dict(summary)}
    (root / RECORDING_FILE).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")


def recorded_options(root: Path) -> RecorderOptions | None:
    """The options ROOT/recording.json says the dataset was recorded with (None: no such file,
    a dataset of before the recorder had options or not the simulator's). Options added later
    than the file take the value that recorded what it holds (`LEGACY_OPTIONS`)."""
    path = Path(root) / RECORDING_FILE
    if not path.is_file():
        return None
    try:
        options = json.loads(path.read_text())["options"]
    except (ValueError, KeyError, TypeError) as error:
        raise MulvprlError(f"{path}: unreadable ({error})") from error
    return RecorderOptions.from_mapping(options, where=f"{path}: ", defaults=LEGACY_OPTIONS)


def check_recording(root: Path, options: RecorderOptions, where: str = "options") -> None:
    """Refuse a dataset recorded with options other than `options`.

    A dataset without recording.json was recorded before the options existed, with every lever
    at its default: it is taken (with a warning) when `options` set no lever, so runs trained on
    it can still be evaluated and flown, and refused otherwise."""
    path = Path(root) / RECORDING_FILE
    hint = "delete the folder to record it again, or point data.root elsewhere"
    if not path.is_file():
        if options.changes():
            levers = ", ".join(options.changes())
            raise MulvprlError(
                f"{root}: holds no {RECORDING_FILE}, so it was recorded before the recorder had "
                f"options, without {levers}; {hint}"
            )
        warnings.warn(
            f"{root}: holds no {RECORDING_FILE} (recorded before the recorder had options); "
            "taken as recorded with the default options",
            stacklevel=2,
        )
        return
    try:
        recorded = json.loads(path.read_text())["options"]
    except (ValueError, KeyError, TypeError) as error:
        raise MulvprlError(f"{path}: unreadable ({error}); {hint}") from error
    diff = differences(recorded, options.as_dict())
    if diff:
        listed = "; ".join(f"{k}: recorded {a!r}, {where} asks {b!r}" for k, (a, b) in diff.items())
        raise MulvprlError(f"{root}: recorded with other simulator options ({listed}); {hint}")


def _flatten(d: Mapping, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in d.items():
        if isinstance(value, Mapping):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = list(value) if isinstance(value, tuple) else value
    return out


def _choice(v: Mapping, key: str, allowed: tuple[str, ...], where: str) -> str:
    value = v[key]
    if value not in allowed:
        raise MulvprlError(f"{where}{key}={value!r}: expected one of {', '.join(allowed)}")
    return str(value)


def _integer(v: Mapping, key: str, low: int, where: str, high: int | None = None) -> int:
    value = v[key]
    integer = not isinstance(value, bool) and isinstance(value, int)
    if not integer or value < low or (high is not None and value > high):
        expected = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise MulvprlError(f"{where}{key}={value!r}: expected an integer {expected}")
    return int(value)


def _number(v: Mapping, key: str, limits: tuple[float, float], where: str) -> float:
    value = v[key]
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if not number or not limits[0] <= float(value) <= limits[1]:
        raise MulvprlError(f"{where}{key}={value!r}: expected a number in {list(limits)}")
    return float(value)


def _optional_number(v: Mapping, key: str, limits: tuple[float, float], where: str) -> float | None:
    if v.get(key) is None:
        return None
    return _number(v, key, limits, where)


def _splits(v: Mapping, key: str, where: str) -> tuple[str, ...]:
    value = v[key]
    if isinstance(value, str) or not isinstance(value, Sequence) or not set(value) <= set(SPLITS):
        raise MulvprlError(f"{where}{key}={value!r}: expected a list of splits out of {SPLITS}")
    return tuple(s for s in SPLITS if s in value)  # a set: order and repeats do not matter


def _numbers(value: Any, n: int) -> bool:
    """Whether `value` is a list of `n` numbers (not bools)."""
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != n:
        return False
    return all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)


def _mix(v: Mapping, key: str, where: str) -> tuple[float, float, float]:
    value = v[key]
    if not _numbers(value, 3) or min(value) < 0 or abs(sum(value) - 1.0) > 1e-6:
        raise MulvprlError(
            f"{where}{key}={value!r}: expected 3 shares >= 0 (corridor, rooms, office) summing to 1"
        )
    return (float(value[0]), float(value[1]), float(value[2]))


def _interval(v: Mapping, key: str, limits: tuple[float, float], where: str) -> tuple[float, float]:
    value = v[key]
    if not _numbers(value, 2) or not limits[0] <= value[0] <= value[1] <= limits[1]:
        raise MulvprlError(
            f"{where}{key}={value!r}: expected [low, high] metres with "
            f"{limits[0]:g} <= low <= high <= {limits[1]:g}"
        )
    return (float(value[0]), float(value[1]))


def _randomise(value: Any, where: str) -> Randomise:
    """`false` (nothing), `true` (RANDOMISE_ALL), or a mapping of factors (the rest off)."""
    if isinstance(value, bool):
        return RANDOMISE_ALL if value else Randomise()
    if not isinstance(value, Mapping):
        raise MulvprlError(f"{where}={value!r}: expected true, false or a mapping of factors")
    known = {f.name: f.type for f in fields(Randomise)}
    kwargs: dict[str, Any] = {}
    for key, item in value.items():
        if key not in known:
            raise MulvprlError(
                f"{where}.{key}: not a randomisation factor; expected one of {', '.join(known)}"
            )
        if key in _LIMITS:
            kwargs[key] = _number(value, key, _LIMITS[key], f"{where}.")
        elif isinstance(item, bool):
            kwargs[key] = item
        else:
            raise MulvprlError(f"{where}.{key}={item!r}: expected true or false")
    return Randomise(**kwargs)
