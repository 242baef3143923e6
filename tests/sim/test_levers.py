"""The recorder's data levers on `tiny`: each changes what it says and nothing else."""

import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from mulvprl.sim import (
    LEGACY_OPTIONS,
    SCALES,
    Camera,
    CollisionRule,
    Pose,
    RecorderOptions,
    dataset_worlds,
    distance_ahead,
    fly_free_view,
    fly_recovery,
    generate_world,
    named_world,
    record_dataset,
)
from mulvprl.sim.expert import ExpertPilot
from mulvprl.sim.options import Randomise
from mulvprl.sim.randomise import vary_view

SPLITS = ("training", "validation", "testing")


def _record(out: Path, **levers) -> Path:
    """A tiny recording with `levers` set and every other lever off (`LEGACY_OPTIONS`)."""
    options = RecorderOptions.from_mapping(
        {"scale": "tiny", "width": 64, "height": 48, "image_format": "png", **levers},
        defaults=LEGACY_OPTIONS,
    )
    record_dataset(out, options=options, progress=False)
    return out


@pytest.fixture(scope="module")
def default(tmp_path_factory) -> Path:
    return _record(tmp_path_factory.mktemp("levers") / "default")


def _experiments(root: Path, split: str, prefix: str = "") -> list[Path]:
    return sorted(p for p in (root / split).iterdir() if p.is_dir() and p.name.startswith(prefix))


def _meta(exp: Path) -> dict:
    return json.loads((exp / "meta.json").read_text())


def _frames(exp: Path) -> np.ndarray:
    paths = sorted((exp / "images").iterdir(), key=lambda p: int(p.stem))
    return np.stack([cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in paths])


def _files(root: Path, split: str) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted((root / split).rglob("*"))
        if p.is_file()
    }


# -- time-to-contact labels -------------------------------------------------------------------
@pytest.mark.parametrize(("speed", "ttc"), [(None, 2.0), (0.2, 4.0)])
def test_ttc_labels_follow_the_rule_on_recorded_distance_and_speed(default, tmp_path, speed, ttc):
    root = _record(tmp_path / "ttc", collision_label="ttc", ttc_s=ttc, flight_speed_mps=speed)
    positives = 0
    for split in SPLITS:
        assert _files(root, split).keys() == _files(default, split).keys()
        for exp in _experiments(root, split, "collision"):
            meta = _meta(exp)
            ahead, v = np.array(meta["distance_ahead"]), np.array(meta["speed"])
            rule = ahead < ttc * (v if speed is None else speed)
            labels = np.loadtxt(exp / "labels.txt", ndmin=1)
            np.testing.assert_array_equal(labels, rule)
            assert (meta["collision_label"], meta["ttc_s"], meta["flight_speed_mps"]) == (
                "ttc",
                ttc,
                speed,
            )
            assert "collision_threshold_m" not in meta
            positives += int(labels.sum())
            # the flights and frames are those of the distance rule: only the labels differ
            before = default / split / exp.name
            assert _meta(before)["pose"] == meta["pose"]
            np.testing.assert_array_equal(_frames(before), _frames(exp))
        for exp in _experiments(root, split, "steer"):
            assert (exp / "sync_steering.txt").read_bytes() == (
                default / split / exp.name / "sync_steering.txt"
            ).read_bytes()
    assert positives > 0


def test_collision_rule_distance_is_the_threshold_and_a_still_drone_never_collides():
    ahead, speeds = np.array([0.5, 0.9, 1.1, 0.3]), np.array([0.5, 0.5, 0.5, 0.0])
    np.testing.assert_array_equal(CollisionRule().labels(ahead, speeds), [1, 1, 0, 1])
    ttc = CollisionRule("ttc", ttc_s=2.0)
    np.testing.assert_array_equal(ttc.labels(ahead, speeds), [1, 1, 0, 0])
    fixed = CollisionRule("ttc", ttc_s=5.0, speed_mps=0.2)  # ≡ the distance rule at 1 m
    np.testing.assert_array_equal(
        fixed.labels(ahead, speeds), CollisionRule().labels(ahead, speeds)
    )


# -- free-view negatives ----------------------------------------------------------------------
def test_free_view_experiments_look_down_free_space_with_correct_labels(default, tmp_path):
    root = _record(tmp_path / "free", free_view_share=1.0, apply_to=["testing"])
    for split in ("training", "validation"):  # not in apply_to: as recorded without the lever
        assert _files(root, split) == _files(default, split)
    exps = _experiments(root, "testing", "collision")
    assert exps and all(_meta(e)["flight"] == "free_view" for e in exps)
    labels, aheads = [], []
    for exp in exps:
        meta = _meta(exp)
        world = named_world(meta["world"])
        ahead = distance_ahead(world, np.array(meta["pose"]))
        np.testing.assert_allclose(meta["distance_ahead"], ahead, atol=1e-4)
        label = np.loadtxt(exp / "labels.txt", ndmin=1)
        np.testing.assert_array_equal(label, ahead < 1.0)
        labels.append(label)
        aheads.append(ahead)
    assert np.concatenate(labels).mean() < 0.2  # mostly "no collision"
    assert np.median(np.concatenate(aheads)) > 2.5  # with a long free view ahead
    summary = json.loads((root / "recording.json").read_text())["splits"]["testing"]
    assert summary["free_view_experiments"] == len(exps)
    assert summary["free_view_frames"] == summary["collision_frames"]


def test_a_share_of_free_views_mixes_them_with_runs_at_walls(tmp_path):
    root = _record(tmp_path / "half", free_view_share=0.5, apply_to=list(SPLITS))
    exps = [e for split in SPLITS for e in _experiments(root, split, "collision")]
    assert {_meta(e).get("flight", "at_wall") for e in exps} == {"free_view", "at_wall"}


# -- recovery starts ----------------------------------------------------------------------------
def test_recovery_experiments_start_facing_a_wall_with_the_experts_steering(default, tmp_path):
    root = _record(tmp_path / "back", recovery_share=1.0, apply_to=["testing"])
    for split in ("training", "validation"):  # not in apply_to: as recorded without the lever
        assert _files(root, split) == _files(default, split)
    assert _files(root, "testing") != _files(default, "testing")
    exps = _experiments(root, "testing", "steer")
    assert exps and all(_meta(e)["flight"] == "recovery" for e in exps)
    firsts = []
    for exp in exps:
        meta = _meta(exp)
        world = named_world(meta["world"])
        poses = np.array(meta["pose"])
        expert = ExpertPilot(world)
        np.testing.assert_allclose(
            meta["label"], [expert.steering(Pose(*p)) for p in poses], atol=1e-5
        )
        firsts.append(float(distance_ahead(world, poses[0])))
    assert all(0.7 < d < 2.6 for d in firsts)  # each starts facing a wall or obstacle
    # the expert turns away: its labels there are large, unlike the centreline flights'
    labels = np.concatenate([_meta(e)["label"][:5] for e in exps])
    assert np.mean(np.abs(labels) > 0.5) > 0.5
    summary = json.loads((root / "recording.json").read_text())["splits"]
    assert summary["testing"]["recovery_experiments"] == len(exps)
    assert "recovery_experiments" not in summary["training"]  # absent where there are none


def test_recovery_flights_are_steering_flights_from_a_pose_facing_a_wall():
    world = named_world("office")
    flight = fly_recovery(world, np.random.default_rng(3), 40)
    assert flight.task == "steering" and 0 < len(flight) <= 40
    assert 0.8 <= distance_ahead(world, flight.poses[0]) <= 2.5


def test_free_view_flights_start_far_from_what_lies_ahead():
    world = named_world("corridor1")
    for seed in range(5):
        flight = fly_free_view(world, np.random.default_rng(seed), 40)
        assert flight.task == "collision" and len(flight) > 5
        assert flight.distance_ahead[0] >= 3.0
        np.testing.assert_array_equal(flight.labels, flight.distance_ahead < 1.0)


def test_open_starts_begin_where_asked_in_the_varied_splits_only(default, tmp_path, monkeypatch):
    """open_start_m moves the collision flights that start in open space (every one, with the
    scale's open share patched to 1) and leaves the splits outside apply_to as they were."""
    for split, plan in SCALES["tiny"].items():
        monkeypatch.setitem(SCALES["tiny"], split, replace(plan, open_share=1.0))
    root = _record(tmp_path / "open", open_start_m=[6.0, 7.0], apply_to=["training"])
    near = _record(tmp_path / "near", apply_to=["training"])
    for split in ("validation", "testing"):
        assert _files(root, split) == _files(near, split)
    metas = [_meta(e) for e in _experiments(root, "training", "collision")]
    firsts = [m["distance_ahead"][0] for m in metas]  # what the first frame's pose faces
    assert firsts and all(6.0 <= d <= 7.0 for d in firsts), firsts
    assert all(m["label"][0] == 0 for m in metas)


# -- domain randomisation ---------------------------------------------------------------------
def test_brightness_and_contrast_change_only_the_look(default, tmp_path):
    root = _record(tmp_path / "look", randomise={"brightness": 0.5, "contrast": 0.4})
    assert _files(root, "testing") == _files(default, "testing")  # not in apply_to
    means, default_means = [], []
    for split in ("training", "validation"):
        for exp in _experiments(root, split):
            meta, before = _meta(exp), default / split / exp.name
            assert meta["pose"] == _meta(before)["pose"]  # the same flights
            look = meta["randomised"]
            assert 0.5 <= look["exposure"] <= 1.5 and 0.6 <= look["contrast"] <= 1.4
            frames, reference = _frames(exp), _frames(before)
            assert not np.array_equal(frames, reference)
            means.append(frames.mean())
            default_means.append(reference.mean())
            # brighter exposure, brighter frames (before the clip at 255)
            expected = look["contrast"] * (look["exposure"] * reference.mean() - 128.0) + 128.0
            assert abs(frames.mean() - np.clip(expected, 0, 255)) < 25.0
    assert np.std(means) > np.std(default_means) + 5.0


def test_randomise_true_is_reproducible_and_varies_every_factor(tmp_path):
    a = _record(tmp_path / "a", randomise=True, free_view_share=0.3)
    b = _record(tmp_path / "b", randomise=True, free_view_share=0.3)
    for split in SPLITS:
        assert _files(a, split) == _files(b, split)
    looks = [_meta(e)["randomised"] for e in _experiments(a, "training")]
    for factor in ("exposure", "contrast", "noise_std", "altitude", "pitch_deg", "motion_blur"):
        assert len({look[factor] for look in looks}) == len(looks), factor
    assert all(look["textures"] and look["lighting"] for look in looks)


def test_pitch_moves_the_horizon_and_defaults_render_as_before(box):
    pose = Pose(0.0, 0.0, 0.0)
    level = Camera(width=64, height=48).render(box, pose)
    same = Camera(width=64, height=48, pitch_deg=0.0, exposure=1.0, contrast=1.0).render(box, pose)
    np.testing.assert_array_equal(level, same)
    # the box world: white walls, black floor and ceiling; nose up shows more floor
    up = Camera(width=64, height=48, pitch_deg=10.0).render(box, pose)
    down = Camera(width=64, height=48, pitch_deg=-10.0).render(box, pose)

    def wall_rows(img):
        rows = np.flatnonzero(img[:, 32] > 100)
        return rows[0], rows[-1]

    assert wall_rows(up)[0] > wall_rows(level)[0] > wall_rows(down)[0]
    assert wall_rows(up)[1] > wall_rows(level)[1] > wall_rows(down)[1]
    dim = Camera(width=64, height=48, exposure=0.5).render(box, pose)
    assert abs(float(dim[level > 100].mean()) - 0.5 * float(level[level > 100].mean())) < 2.0


def test_textures_and_lighting_are_drawn_anew_on_the_same_geometry(box):
    world = generate_world(np.random.default_rng(3), "rooms")
    camera = Camera(width=64, height=48, noise_std=2.0)
    r = Randomise(textures=True, lighting=True)
    seen, eye, look = vary_view(world, camera, np.random.default_rng(0), r)
    np.testing.assert_array_equal(seen.segments, world.segments)
    np.testing.assert_array_equal(seen.seg_u, world.seg_u)
    assert seen.atlas.shape == world.atlas.shape and not np.array_equal(seen.atlas, world.atlas)
    assert seen.lighting != world.lighting and look["textures"] and look["lighting"]
    # no camera factor on: the camera as it was
    assert (eye.exposure, eye.contrast, eye.pitch_deg, eye.motion_blur) == (1.0, 1.0, 0.0, 0.0)
    assert (eye.noise_std, eye.altitude) == (camera.noise_std, camera.altitude)
    # a world built by hand has no strips to texture anew: it keeps its own
    assert vary_view(box, camera, np.random.default_rng(0), r)[0].atlas is box.atlas


@pytest.mark.parametrize("kind", ["corridor", "rooms", "office"])
def test_width_and_clutter_change_procedural_worlds_only_when_asked(kind):
    def build(**kw):
        return generate_world(np.random.default_rng(11), kind, **kw)

    plain, again = build(), build(width_scale=1.0, clutter=0.0)
    np.testing.assert_array_equal(plain.segments, again.segments)
    np.testing.assert_array_equal(plain.atlas, again.atlas)
    wide = build(width_scale=1.3)
    if kind == "office":  # the room is larger
        assert np.ptp(wide.segments) > 1.2 * np.ptp(plain.segments)
    else:  # the corridors are wider
        s = np.linspace(0.0, min(plain.length, wide.length), 50)
        wider = np.median(wide.clearance(wide.point_at(s)))
        assert wider > 1.15 * np.median(plain.clearance(plain.point_at(s)))
    cluttered = build(clutter=1.0, clutter_rng=np.random.default_rng(0))
    assert cluttered.segments.shape[0] > plain.segments.shape[0]
    # the centreline stays clear for the expert: the boxes keep 0.45 m from it
    path = cluttered.point_at(np.linspace(0.0, cluttered.length, 200))
    assert cluttered.clearance(path).min() >= min(0.45, plain.clearance(path).min()) - 1e-9


# -- the mix of world kinds --------------------------------------------------------------------
def test_world_mix_draws_the_kinds_asked_in_the_varied_splits_only():
    def kinds(options: RecorderOptions) -> dict[str, list[str]]:
        worlds = dataset_worlds(options.scale, options.seed, options)
        return {split: [w.name.split("-")[-1] for w in worlds[split]] for split in SPLITS}

    small = {"scale": "small", "seed": 0}
    default = kinds(RecorderOptions.from_mapping(small))
    offices = kinds(RecorderOptions.from_mapping({**small, "world_mix": [0, 0, 1]}))
    assert set(default["training"]) == {"corridor", "rooms", "office"}
    assert offices["training"] == ["office"] * len(default["training"])
    assert offices["testing"] == default["testing"]  # named worlds; testing is not in apply_to
    assert offices["validation"] == ["office"] * len(default["validation"])
    kept = kinds(RecorderOptions.from_mapping({**small, "world_mix": [0, 0, 1], "apply_to": []}))
    assert kept == default


def test_world_mix_records_those_worlds(tmp_path):
    root = _record(tmp_path / "offices", world_mix=[0.0, 0.0, 1.0])
    worlds = {_meta(e)["world"] for e in _experiments(root, "training")}
    assert worlds and all(w.endswith("-office") for w in worlds)
    recording = json.loads((root / "recording.json").read_text())
    assert recording["options"]["world_mix"] == [0.0, 0.0, 1.0]
