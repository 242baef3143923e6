"""Record simulator datasets in the DroNet/HDIN layout of SPEC §4, split by world, atomically."""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from mulvprl.errors import MulvprlError
from mulvprl.sim.camera import BASE_NOISE_STD, Camera
from mulvprl.sim.dynamics import CAMERA_RATE_HZ, Pose
from mulvprl.sim.flights import (
    OPEN_START,
    CollisionRule,
    Flight,
    fly_collision,
    fly_free_view,
    fly_recovery,
    fly_steering,
)
from mulvprl.sim.free_space import FreeSpaceLabels
from mulvprl.sim.options import Randomise, RecorderOptions, write_recording
from mulvprl.sim.pictures import contact_sheet, draw_map
from mulvprl.sim.randomise import vary_view, world_variation
from mulvprl.sim.world import World
from mulvprl.sim.worlds import WORLD_KINDS, WORLD_MIX, generate_world, named_world
from mulvprl.tasks import COLL_FILE, SPLITS, STEER_FILE, TESTING, TRAINING, VALIDATION

TEST_STEERING_WORLDS = ("corridor1", "corridor2")
TEST_COLLISION_WORLDS = ("corridor1", "corridor2", "deadend", "office")
FRAME_NS = int(1e9 / CAMERA_RATE_HZ)
FIRST_TIMESTAMP_NS = 1_600_000_000_000_000_000
STEER_HEADER = "# steering,timestamp_ns,speed_mps"


@dataclass(frozen=True)
class SplitPlan:
    """Frame budgets of one split, trajectory lengths, and how many procedural worlds it gets."""

    steer_frames: int
    coll_frames: int
    steer_len: tuple[int, int]
    coll_len: int  # most frames of one collision flight
    coll_start: tuple[float, float]  # metres ahead where collision flights begin
    n_worlds: int  # procedural worlds; the testing split flies the named worlds instead
    open_share: float = 0.0  # collision flights that start in open space (open_start_m away)


_FAR = (1.2, 2.6)
SCALES: dict[str, dict[str, SplitPlan]] = {
    "tiny": {
        TRAINING: SplitPlan(30, 27, (10, 10), 9, (0.9, 1.4), 2),
        VALIDATION: SplitPlan(20, 18, (10, 10), 9, (0.9, 1.4), 1),
        TESTING: SplitPlan(20, 18, (10, 10), 9, (0.9, 1.4), 0),
    },
    "small": {
        TRAINING: SplitPlan(3000, 1200, (120, 250), 80, _FAR, 10, 0.3),
        VALIDATION: SplitPlan(450, 180, (120, 250), 80, _FAR, 3, 0.3),
        TESTING: SplitPlan(600, 240, (100, 200), 80, _FAR, 0, 0.3),
    },
    "paper": {
        TRAINING: SplitPlan(10000, 3400, (150, 350), 80, _FAR, 30, 0.3),
        VALIDATION: SplitPlan(1500, 500, (150, 350), 80, _FAR, 6, 0.3),
        TESTING: SplitPlan(1500, 500, (150, 350), 80, _FAR, 0, 0.3),
    },
}


@dataclass(frozen=True)
class SplitSummary:
    worlds: tuple[str, ...]
    steering_experiments: int
    steering_frames: int
    collision_experiments: int
    collision_frames: int
    collision_positive: int
    steering_min: float
    steering_max: float
    steering_nonzero: float  # share of |steering| > 0.05
    free_view_experiments: int = 0
    free_view_frames: int = 0
    free_view_positive: int = 0
    recovery_experiments: int = 0
    recovery_frames: int = 0

    def as_dict(self) -> dict:
        """JSON-ready; the recovery counts only where there were any (recording.json of a
        dataset without them stays as it was)."""
        d = asdict(self)
        if not self.recovery_experiments:
            del d["recovery_experiments"], d["recovery_frames"]
        return d


@dataclass(frozen=True)
class DatasetSummary:
    """What record_dataset wrote; `table()` renders it for the console and the docs."""

    root: Path
    scale: str
    seed: int
    width: int
    height: int
    image_format: str
    splits: dict[str, SplitSummary] = field(default_factory=dict)
    options: RecorderOptions | None = None

    def table(self) -> str:
        free = any(s.free_view_experiments for s in self.splits.values())
        back = any(s.recovery_experiments for s in self.splits.values())
        changes = self.options.changes() if self.options is not None else {}
        lines = [
            f"Dataset {self.root} (scale={self.scale}, seed={self.seed}, "
            f"{self.width}x{self.height} {self.image_format})",
            *(["options: " + " ".join(f"{k}={v}" for k, v in changes.items())] if changes else []),
            "",
            "| split | worlds | steer exp / frames | steering range | non-zero "
            "| coll exp / frames | coll=1 |"
            + (" free-view exp / frames | free-view coll=1 |" if free else "")
            + (" recovery exp / frames |" if back else ""),
            "|---|---|---|---|---|---|---|"
            + ("---|---|" if free else "")
            + ("---|" if back else ""),
        ]
        for name, s in self.splits.items():
            pos = s.collision_positive / max(1, s.collision_frames)
            row = (
                f"| {name} | {len(s.worlds)} | {s.steering_experiments} / {s.steering_frames} | "
                f"[{s.steering_min:+.2f}, {s.steering_max:+.2f}] | {s.steering_nonzero:.0%} | "
                f"{s.collision_experiments} / {s.collision_frames} | {pos:.0%} |"
            )
            if free:
                fpos = s.free_view_positive / max(1, s.free_view_frames)
                row += f" {s.free_view_experiments} / {s.free_view_frames} | {fpos:.0%} |"
            if back:
                row += f" {s.recovery_experiments} / {s.recovery_frames} |"
            lines.append(row)
        return "\n".join(lines)


def _split_streams(seed: int) -> dict[str, list[np.random.SeedSequence]]:
    """Per split the random streams of a dataset's seed: worlds, steering, collision, clock, and
    the levers' (per-world randomisation, per-experiment randomisation, free views, recovery
    starts). The first four are those of every recording; the levers draw from a fifth child of
    the split (children by index: a lever added later leaves the others' draws alone), so with
    every lever off the data are those of before the levers."""
    streams = {}
    for split, split_seq in zip(SPLITS, np.random.SeedSequence(seed).spawn(3), strict=True):
        *base, lever_seq = split_seq.spawn(5)
        streams[split] = [*base, *lever_seq.spawn(4)]
    return streams


def _split_worlds(
    split: str,
    plan: SplitPlan,
    seq: np.random.SeedSequence,
    randomise: Randomise,
    vary_seq: np.random.SeedSequence,
    mix: tuple[float, float, float] = WORLD_MIX,
) -> tuple[list, list]:
    """(steering worlds, collision worlds): named ones for testing, fresh ones otherwise, of the
    kinds drawn with the shares `mix`; the per-world factors of `randomise` draw from
    `vary_seq`, one child per world."""
    if split == TESTING:
        return [named_world(n) for n in TEST_STEERING_WORLDS], [
            named_world(n) for n in TEST_COLLISION_WORLDS
        ]
    worlds = []
    for i, (child, vary) in enumerate(
        zip(seq.spawn(plan.n_worlds), vary_seq.spawn(plan.n_worlds), strict=True)
    ):
        rng = np.random.default_rng(child)
        kind = str(rng.choice(WORLD_KINDS, p=list(mix)))
        extra: dict = {}
        if randomise.per_world:
            scale, clutter_rng = world_variation(np.random.default_rng(vary), randomise)
            extra = {"width_scale": scale, "clutter": randomise.clutter, "clutter_rng": clutter_rng}
        worlds.append(generate_world(rng, kind, name=f"{split}{i:02d}-{kind}", **extra))
    return worlds, worlds


def _check_scale(scale: str) -> None:
    if scale not in SCALES:
        raise MulvprlError(f"scale={scale!r}: expected one of {', '.join(SCALES)}")


def dataset_worlds(
    scale: str, seed: int, options: RecorderOptions | None = None
) -> dict[str, tuple[World, ...]]:
    """Per split the worlds `record_dataset(scale=scale, seed=seed)` flies, without recording;
    with `options`, those of `record_dataset(options=options)` (its scale and seed, and the
    `world_mix` and the widths and clutter of `options.randomise` in the splits of
    `options.apply_to`).

    The same streams as the recording draw them, so held-out worlds can be checked against
    every dataset a seed can produce (`mulvprl.sim.suite.dataset_fingerprints`).
    """
    if options is None:
        _check_scale(scale)
        options = RecorderOptions(scale=scale, seed=seed)
    worlds = {}
    for split, streams in _split_streams(options.seed).items():
        varied = split in options.apply_to
        randomise = options.randomise if varied else Randomise()
        mix = options.world_mix if varied else WORLD_MIX
        plan = SCALES[options.scale][split]
        steer, coll = _split_worlds(split, plan, streams[0], randomise, streams[4], mix)
        worlds[split] = tuple({id(w): w for w in steer + coll}.values())
    return worlds


def _encode(image: np.ndarray, image_format: str) -> bytes:
    params = (
        [cv2.IMWRITE_JPEG_QUALITY, 92]
        if image_format == "jpg"
        else [cv2.IMWRITE_PNG_COMPRESSION, 3]
    )
    ok, buf = cv2.imencode(f".{image_format}", image, params)
    if not ok:
        raise MulvprlError(f"image_format={image_format!r}: OpenCV could not encode the frame")
    return buf.tobytes()


def _write_experiment(
    folder: Path,
    flight: Flight,
    frames: list[np.ndarray],
    t0: int,
    meta: dict,
    image_format: str,
    rule: CollisionRule = CollisionRule(),  # noqa: B008 (frozen)
    *,
    free_space: FreeSpaceLabels | None = None,
    world: World | None = None,
) -> None:
    """`free_space` (with the flight's `world`) adds FOLDER/free_space.txt."""
    images = folder / "images"
    images.mkdir(parents=True)
    stamps = t0 + FRAME_NS * np.arange(len(flight), dtype=np.int64)
    for stamp, frame in zip(stamps, frames, strict=True):
        (images / f"{stamp}.{image_format}").write_bytes(_encode(frame, image_format))
    if flight.task == "steering":
        rows = [
            f"{s:.6f},{t},{v:.4f}"
            for s, t, v in zip(flight.labels, stamps, flight.speeds, strict=True)
        ]
        (folder / STEER_FILE).write_text("\n".join([STEER_HEADER, *rows]) + "\n")
    else:
        (folder / COLL_FILE).write_text("".join(f"{int(y)}\n" for y in flight.labels))
    meta = {
        **meta,
        "world": flight.world,
        "task": flight.task,
        "frame_rate_hz": CAMERA_RATE_HZ,
        "timestamps_ns": [int(t) for t in stamps],
        "pose": np.round(flight.poses, 6).tolist(),
        "speed": np.round(flight.speeds, 6).tolist(),
        "label": [round(float(y), 6) for y in flight.labels],
    }
    if flight.distance_ahead is not None:
        meta["distance_ahead"] = np.round(flight.distance_ahead, 6).tolist()
        meta.update(rule.meta())
    if free_space is not None and world is not None:
        free_space.write(folder, world, flight.poses)
        meta["free_space"] = free_space.meta()
    (folder / "meta.json").write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n")


@contextmanager
def _atomic_folder(out: Path, overwrite: bool) -> Iterator[Path]:
    """Yield a temporary sibling of `out`, renamed to `out` only when the body succeeds."""
    if out.exists() and not out.is_dir():
        raise MulvprlError(f"out={out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise MulvprlError(f"out={out}: folder is not empty; pass overwrite=true to replace it")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if out.is_dir():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
        out.rename(old / "data")
        tmp.rename(out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        tmp.rename(out)


class _Progress:
    """A rich progress bar over frames, or nothing."""

    def __init__(self, enabled: bool, total: int) -> None:
        self.bar = None
        if enabled:
            from rich.progress import Progress

            self.bar = Progress()
            self.task = self.bar.add_task("simulating frames", total=total)
            self.bar.start()

    def advance(self, n: int, split: str) -> None:
        if self.bar is not None:
            self.bar.update(self.task, advance=n, description=f"simulating {split}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.update(self.task, completed=self.bar.tasks[0].total)
            self.bar.stop()


def _fly(
    task: str,
    world: World,
    rng: np.random.Generator,
    plan: SplitPlan,
    left: int,
    free_view: bool = False,
    recovery: bool = False,
    tie_break: str = "none",
    open_start: tuple[float, float] = OPEN_START,
) -> tuple[int, Flight]:
    """One flight of `task` of at most `left` frames: (frames asked for, the flight); the
    expert's flights with its `tie_break`; `plan.open_share` of the collision flights start
    `open_start` metres from what they fly at."""
    if task == "steering":
        n = min(int(rng.integers(plan.steer_len[0], plan.steer_len[1] + 1)), left)
        fly = fly_recovery if recovery else fly_steering
        return n, fly(world, rng, n, tie_break=tie_break)
    n = min(plan.coll_len, left)
    if free_view:
        return n, fly_free_view(world, rng, n, tie_break=tie_break)
    start = open_start if rng.random() < plan.open_share else plan.coll_start
    return n, fly_collision(world, rng, n, start_range=start)


def _record_split(
    root: Path,
    split: str,
    plan: SplitPlan,
    streams: list[np.random.SeedSequence],
    camera: Camera,
    options: RecorderOptions,
    bar: _Progress,
    gallery: list,
    paths: dict,
) -> SplitSummary:
    world_seq, steer_seq, coll_seq, time_seq, world_lever_seq, *lever_seqs = streams
    view_seq, free_seq, back_seq = lever_seqs
    varied = split in options.apply_to
    randomise = options.randomise if varied else Randomise()
    free_share = options.free_view_share if varied else 0.0
    back_share = options.recovery_share if varied else 0.0
    open_start = options.open_start_m if varied else OPEN_START
    view_rng, free_rng = np.random.default_rng(view_seq), np.random.default_rng(free_seq)
    back_rng = np.random.default_rng(back_seq)
    rule = options.collision_rule
    tie_break = options.expert_tie_break
    mix = options.world_mix if varied else WORLD_MIX
    steer_worlds, coll_worlds = _split_worlds(
        split, plan, world_seq, randomise, world_lever_seq, mix
    )
    clock = np.random.default_rng(time_seq)
    t0 = FIRST_TIMESTAMP_NS + int(clock.integers(0, 10**16))
    counts = {"steering": [0, 0], "collision": [0, 0]}
    labels: dict[str, list] = {"steering": [], "collision": []}
    free = [0, 0, 0]  # free-view experiments, frames, positives
    back = [0, 0]  # recovery experiments, frames
    for task, worlds, budget, task_seq in (
        ("steering", steer_worlds, plan.steer_frames, steer_seq),
        ("collision", coll_worlds, plan.coll_frames, coll_seq),
    ):
        rng = np.random.default_rng(task_seq)
        done, attempts = 0, 0
        while done < budget:
            attempts += 1
            if attempts > 50 + 4 * budget:
                raise MulvprlError(f"world {worlds[0].name!r}: flights keep ending empty ({task})")
            world: World = worlds[attempts % len(worlds)]
            free_view = task == "collision" and free_share > 0.0 and free_rng.random() < free_share
            recovery = task == "steering" and back_share > 0.0 and back_rng.random() < back_share
            n, flight = _fly(
                task, world, rng, plan, budget - done, free_view, recovery, tie_break, open_start
            )
            if len(flight) < min(5, n):
                continue
            meta: dict = {"seed": options.seed, "split": split}
            if task == "collision":
                flight = rule.relabel(flight)
            if free_view:
                meta["flight"] = "free_view"
                free = [free[0] + 1, free[1] + len(flight), free[2] + int(flight.labels.sum())]
            if recovery:
                meta["flight"] = "recovery"
                back = [back[0] + 1, back[1] + len(flight)]
            seen, eye = world, camera
            if randomise.per_experiment:
                seen, eye, meta["randomised"] = vary_view(world, camera, view_rng, randomise)
            frames = [eye.render(seen, Pose(*map(float, p)), rng) for p in flight.poses]
            counts[task][0] += 1
            folder = (
                root
                / split
                / f"{'steer' if task == 'steering' else 'collision'}{counts[task][0]:03d}"
            )
            _write_experiment(
                folder,
                flight,
                frames,
                t0,
                meta,
                options.image_format,
                rule,
                free_space=options.free_space,
                world=world,
            )
            t0 += FRAME_NS * len(flight) + int(clock.integers(5, 60)) * 10**9
            done += len(flight)
            labels[task].append(flight.labels)
            paths.setdefault(world.name, (world, [], []))[1 if task == "steering" else 2].append(
                flight.poses
            )
            mid = len(flight) // 2
            caption = (
                f"{split[:5]} steer {flight.labels[mid]:+.2f}"
                if task == "steering"
                else f"{split[:5]} coll {int(flight.labels[mid])} {flight.distance_ahead[mid]:.1f}m"
            )
            gallery.append((frames[mid], caption))
            bar.advance(len(flight), split)
        counts[task][1] = done
    steer = np.concatenate(labels["steering"]) if labels["steering"] else np.zeros(1)
    coll = np.concatenate(labels["collision"]) if labels["collision"] else np.zeros(0)
    return SplitSummary(
        worlds=tuple(sorted({w.name for w in steer_worlds + coll_worlds})),
        steering_experiments=counts["steering"][0],
        steering_frames=counts["steering"][1],
        collision_experiments=counts["collision"][0],
        collision_frames=counts["collision"][1],
        collision_positive=int(coll.sum()),
        steering_min=float(steer.min()),
        steering_max=float(steer.max()),
        steering_nonzero=float(np.mean(np.abs(steer) > 0.05)),
        free_view_experiments=free[0],
        free_view_frames=free[1],
        free_view_positive=free[2],
        recovery_experiments=back[0],
        recovery_frames=back[1],
    )


def _write_pictures(folder: Path, gallery: list, paths: dict) -> None:
    folder.mkdir()
    for name, (world, steer, coll) in sorted(paths.items()):
        cv2.imwrite(str(folder / f"map_{name}.png"), draw_map(world, steer, coll))
    pick = np.linspace(0, len(gallery) - 1, min(24, len(gallery))).round().astype(int)
    sheet = contact_sheet([gallery[i][0] for i in pick], [gallery[i][1] for i in pick])
    cv2.imwrite(str(folder / "contact_sheet.png"), sheet)


def record_dataset(
    out: Path,
    scale: str = "small",
    seed: int = 0,
    width: int = 324,
    height: int = 244,
    image_format: str = "jpg",
    overwrite: bool = False,
    progress: bool = True,
    pictures: bool = False,
    *,
    options: RecorderOptions | None = None,
) -> DatasetSummary:
    """Write OUT/{training,validation,testing}/{steerNNN,collisionNNN}/ for `scale`.

    Same options → byte-identical files. `options` (collision labels, free-view negatives, domain
    randomisation: `RecorderOptions`) replaces scale, seed, width, height and image_format when
    given. OUT/recording.json states the options. The data appear at OUT only once complete
    (written to a temporary sibling folder, then renamed); a non-empty OUT is refused unless
    `overwrite`. `pictures` adds OUT/pictures/ (a map per world with the flown paths, a contact
    sheet).
    """
    if options is None:
        options = RecorderOptions.from_mapping(
            {
                "scale": scale,
                "seed": seed,
                "width": width,
                "height": height,
                "image_format": image_format,
            }
        )
    camera = Camera(width=options.width, height=options.height, noise_std=BASE_NOISE_STD)
    out = Path(out)
    plans = SCALES[options.scale]
    total = sum(p.steer_frames + p.coll_frames for p in plans.values())
    summaries: dict[str, SplitSummary] = {}
    gallery: list = []
    paths: dict = {}
    with _atomic_folder(out, overwrite) as tmp:
        bar = _Progress(progress, total)
        try:
            for split, streams in _split_streams(options.seed).items():
                summaries[split] = _record_split(
                    tmp, split, plans[split], streams, camera, options, bar, gallery, paths
                )
        finally:
            bar.close()
        write_recording(tmp, options, {k: v.as_dict() for k, v in summaries.items()})
        if pictures:
            _write_pictures(tmp / "pictures", gallery, paths)
    return DatasetSummary(
        out,
        options.scale,
        options.seed,
        options.width,
        options.height,
        options.image_format,
        summaries,
        options,
    )
