"""DAgger's data: the visited states' labels are the expert's, and a round's dataset is the
previous one, unchanged, plus the new experiments."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from shared import TINY_SIZE

from mulvprl.control import Prediction
from mulvprl.datamodules.layout import read_split
from mulvprl.errors import MulvprlError
from mulvprl.sim import (
    Camera,
    CollisionRule,
    ExpertPilot,
    Pose,
    collision_label,
    distance_ahead,
    fly_collision,
    fly_steering,
)
from mulvprl.sim.dagger import (
    VisitedStates,
    expert_labels,
    read_round,
    recorded_worlds,
    write_round,
)
from mulvprl.sim.options import RANDOMISE_ALL, RECORDING_FILE, recorded_options
from mulvprl.sim.recorder import dataset_worlds
from mulvprl.tasks import SPLITS, TRAINING
from mulvprl.training.dagger import DaggerOptions, flight_starts, fly_visits

WORLDS = dataset_worlds("tiny", 0)[TRAINING]
CAMERA = Camera(width=TINY_SIZE[0], height=TINY_SIZE[1], noise_std=2.0)


class ConstantPolicy:
    """A batched camera policy that always says the same: flies without a network."""

    def __init__(self, streams: int, steer: float) -> None:
        self.streams, self.steer = streams, steer

    def reset(self, streams=None) -> None:
        """Stateless."""

    def step(self, frames, streams=None) -> list[Prediction]:
        return [Prediction(steer=self.steer, coll_prob=0.0) for _ in frames]


@pytest.fixture(scope="module")
def visits() -> list[VisitedStates]:
    flights = DaggerOptions(flights_per_world=2, time_limit_s=4.0, trap_time_s=2.0)
    return fly_visits(ConstantPolicy(3, steer=0.4), WORLDS, CAMERA, flights, seed=[0, 1])


def tree_digest(root: Path) -> dict[str, str]:
    """sha256 of every file below root (symbolic links followed), by relative path."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def test_expert_labels_are_the_recorders_labels() -> None:
    world, rng = WORLDS[1], np.random.default_rng(3)
    steering = fly_steering(world, rng, 60)
    collision = fly_collision(world, rng, 60)
    assert collision.labels.min() == 0 and collision.labels.max() == 1
    assert np.array_equal(expert_labels(world, steering.poses)[0], steering.labels)
    assert np.array_equal(expert_labels(world, collision.poses)[1], collision.labels)


def test_visited_states_are_flown_from_the_start_and_from_the_centreline(visits) -> None:
    assert len(visits) == 4
    assert np.allclose(visits[0].poses[0], WORLDS[0].start.as_array())
    assert np.allclose(visits[2].poses[0], WORLDS[1].start.as_array())
    for v in visits:
        assert len(v) == len(v.speeds) >= 10 and v.speeds[0] == 0.0
    again = fly_visits(
        ConstantPolicy(3, 0.4),
        WORLDS,
        CAMERA,
        DaggerOptions(flights_per_world=2, time_limit_s=4.0, trap_time_s=2.0),
        seed=[0, 1],
    )
    assert all(np.array_equal(a.poses, b.poses) for a, b in zip(again, visits, strict=True))


def test_flight_starts_lie_on_the_centreline_facing_along_it() -> None:
    world = WORLDS[0]
    starts = flight_starts(world, 4, np.random.default_rng(0))
    assert starts[0] is world
    for copy in starts[1:]:
        xy = np.array(copy.start.xy)
        s = world.progress(xy)
        assert np.allclose(world.point_at(s), xy, atol=1e-6)
        assert copy.start.yaw == pytest.approx(world.heading_at(s))
        assert np.array_equal(copy.segments, world.segments)


def test_dagger_labels_are_the_experts_on_the_visited_states(visits, tmp_path: Path) -> None:
    base = tmp_path / "base"
    for split in SPLITS:  # a minimal previous dataset: one experiment per split
        (base / split / "steer001" / "images").mkdir(parents=True)
    summary = write_round(tmp_path / "round1", base, visits, 1, CAMERA, seed=0)
    assert summary.experiments == len(visits) and summary.frames == sum(map(len, visits))
    assert read_round(tmp_path / "round1") == summary
    training = tmp_path / "round1" / TRAINING
    for i, v in enumerate(visits, start=1):
        steer_dir = training / f"dagger1_steer{i:03d}"
        coll_dir = training / f"dagger1_collision{i:03d}"
        rows = np.loadtxt(steer_dir / "sync_steering.txt", delimiter=",", comments="#", ndmin=2)
        expert = ExpertPilot(v.world)
        poses = [Pose(*map(float, p)) for p in v.poses]
        assert np.allclose(rows[:, 0], [expert.steering(p) for p in poses], atol=1e-6)
        coll = np.loadtxt(coll_dir / "labels.txt", dtype=np.int64, ndmin=1)
        assert coll.tolist() == [collision_label(v.world, p) for p in poses]
        meta = json.loads((coll_dir / "meta.json").read_text())
        assert meta["world"] == v.world.name and meta["dagger_round"] == 1
        assert np.allclose(meta["pose"], v.poses, atol=1e-6)
        for folder in (steer_dir, coll_dir):
            assert len(list((folder / "images").iterdir())) == len(v)


def test_a_round_keeps_the_previous_dataset_and_adds_its_experiments(
    tiny_sim_root: Path, visits, tmp_path: Path
) -> None:
    before = tree_digest(tiny_sim_root)
    one = tmp_path / "round1" / "data"
    write_round(one, tiny_sim_root, visits[:2], 1, CAMERA, seed=0)
    two = tmp_path / "round2" / "data"
    write_round(two, one, visits[2:], 2, CAMERA, seed=0)
    assert tree_digest(tiny_sim_root) == before  # the base is untouched
    base_names = {t.name for t in read_split(tiny_sim_root, TRAINING)}
    for root, rounds in ((one, (1,)), (two, (1, 2))):
        names = {t.name for t in read_split(root, TRAINING)}
        tasks = ("steer", "collision")
        added = {f"dagger{r}_{task}{i:03d}" for r in rounds for task in tasks for i in (1, 2)}
        assert names == base_names | added
        for name in base_names:  # every base experiment, byte for byte
            assert (root / TRAINING / name).resolve() == tiny_sim_root / TRAINING / name
            assert tree_digest(root / TRAINING / name) == tree_digest(
                tiny_sim_root / TRAINING / name
            )
        for split in SPLITS[1:]:
            assert (root / split).resolve() == (tiny_sim_root / split).resolve()
    # round 2 links round 1's own experiments; it writes only its own
    assert (two / TRAINING / "dagger1_steer001").resolve() == one / TRAINING / "dagger1_steer001"
    assert not (two / TRAINING / "dagger2_steer001").is_symlink()


def test_a_round_written_through_a_linked_output_folder_links_its_dataset(
    tiny_sim_root: Path, visits, tmp_path: Path
) -> None:
    real = tmp_path / "disk" / "mulvprl" / "outputs"
    real.mkdir(parents=True)
    (tmp_path / "outputs").symlink_to(real)  # e.g. outputs/ on another disk, at another depth
    out = tmp_path / "outputs" / "runs" / "round1" / "data"
    write_round(out, tiny_sim_root, visits[:1], 1, CAMERA, seed=0)
    for split in SPLITS[1:]:
        assert (out / split).is_dir()
        assert (out / split).resolve() == (tiny_sim_root / split).resolve()
    assert all((out / TRAINING / t.name).is_dir() for t in read_split(tiny_sim_root, TRAINING))


def test_short_flights_are_left_out_and_bad_rounds_refused(visits, tmp_path: Path) -> None:
    base = tmp_path / "base"
    for split in SPLITS:
        (base / split / "steer001" / "images").mkdir(parents=True)
    short = VisitedStates(WORLDS[0], visits[0].poses[:5], visits[0].speeds[:5], "collision")
    summary = write_round(tmp_path / "r1", base, [short, visits[0]], 1, CAMERA, min_frames=10)
    assert summary.experiments == 1 and summary.outcomes["collision"] == 1
    assert not (tmp_path / "r1" / TRAINING / "dagger1_steer002").exists()
    with pytest.raises(MulvprlError, match="not empty"):
        write_round(tmp_path / "r1", base, [visits[0]], 1, CAMERA)
    with pytest.raises(MulvprlError, match="numbered from 1"):
        write_round(tmp_path / "r0", base, [visits[0]], 0, CAMERA)
    with pytest.raises(MulvprlError, match="not a dataset"):
        write_round(tmp_path / "r2", tmp_path / "nothing", [visits[0]], 1, CAMERA)


def test_the_recorded_worlds_are_the_recorders_training_worlds(tiny_sim_root: Path) -> None:
    assert recorded_worlds(tiny_sim_root) == {w.name for w in WORLDS}


def test_a_round_labels_and_looks_as_its_dataset_was_recorded(
    tiny_sim_root: Path, visits, tmp_path: Path
) -> None:
    rule = CollisionRule(kind="ttc", ttc_s=2.5)
    out = tmp_path / "round1"
    write_round(out, tiny_sim_root, visits[:1], 1, CAMERA, rule=rule, randomise=RANDOMISE_ALL)
    assert (out / RECORDING_FILE).read_bytes() == (tiny_sim_root / RECORDING_FILE).read_bytes()
    v = visits[0]
    coll = np.loadtxt(out / TRAINING / "dagger1_collision001" / "labels.txt", dtype=np.int64)
    ahead = distance_ahead(v.world, v.poses)
    assert coll.tolist() == (ahead < 2.5 * v.speeds).astype(int).tolist()
    meta = json.loads((out / TRAINING / "dagger1_collision001" / "meta.json").read_text())
    assert meta["collision_label"] == "ttc" and set(meta["randomised"]) >= {"exposure", "lighting"}
    plain = tmp_path / "plain"
    write_round(plain, tiny_sim_root, visits[:1], 1, CAMERA)
    frame = sorted((out / TRAINING / "dagger1_steer001" / "images").iterdir())[0]
    same = plain / TRAINING / "dagger1_steer001" / "images" / frame.name
    assert frame.read_bytes() != same.read_bytes()  # another look
    assert recorded_options(out) == recorded_options(tiny_sim_root)
    assert recorded_options(tiny_sim_root).scale == "tiny"
    assert recorded_options(tmp_path) is None
