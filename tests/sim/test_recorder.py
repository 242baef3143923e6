import hashlib
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from shared import compose_app

from mulvprl.apps import simulate
from mulvprl.errors import MulvprlError
from mulvprl.sim import (
    LEGACY_OPTIONS,
    ExpertPilot,
    Pose,
    distance_ahead,
    named_world,
    record_dataset,
)
from mulvprl.sim import recorder as recorder_module

SPLITS = ("training", "validation", "testing")


def _record(out: Path, seed: int = 0, **kw) -> object:
    kw = {"width": 64, "height": 48, "progress": False, **kw}
    return record_dataset(out, scale="tiny", seed=seed, **kw)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "data"
    _record(out)
    return out


def _digest(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _experiments(root: Path, split: str) -> list[Path]:
    return sorted(p for p in (root / split).iterdir() if p.is_dir())


def test_layout_follows_dronet_parsing_rules(dataset):
    steering, collision = [], []
    for split in SPLITS:
        exps = _experiments(dataset, split)
        assert any(p.name.startswith("steer") for p in exps)
        assert any(p.name.startswith("collision") for p in exps)
        for exp in exps:
            frames = sorted((exp / "images").iterdir(), key=lambda p: int(p.stem))
            assert all(p.suffix == ".jpg" for p in frames)
            stamps = np.array([int(p.stem) for p in frames])
            assert np.all(np.diff(stamps) == 100_000_000)  # 10 Hz, nanoseconds
            if (exp / "sync_steering.txt").exists():
                assert exp.name.startswith("steer")
                lines = (exp / "sync_steering.txt").read_text().splitlines()
                assert lines[0].startswith("#") and not any(li.startswith("#") for li in lines[1:])
                rows = np.loadtxt(exp / "sync_steering.txt", delimiter=",", skiprows=1, ndmin=2)
                assert rows.shape[0] == len(frames)
                written = [int(li.split(",")[1]) for li in lines[1:]]  # exact: beyond float64
                np.testing.assert_array_equal(written, stamps)
                steering.append(rows[:, 0])
            else:
                assert exp.name.startswith("collision")
                labels = np.loadtxt(exp / "labels.txt", ndmin=1)
                assert labels.shape[0] == len(frames)
                collision.append(labels)
    steer, coll = np.concatenate(steering), np.concatenate(collision)
    assert np.all(np.abs(steer) <= 1.0) and steer.min() < 0.0 < steer.max()
    assert set(np.unique(coll)) == {0.0, 1.0}


def test_splits_share_no_world_and_tests_fly_the_named_worlds(dataset):
    worlds = {
        split: {
            json.loads((e / "meta.json").read_text())["world"] for e in _experiments(dataset, split)
        }
        for split in SPLITS
    }
    assert not worlds["training"] & worlds["validation"]
    assert not (worlds["training"] | worlds["validation"]) & worlds["testing"]
    assert {"corridor1", "corridor2"} <= worlds["testing"]
    assert worlds["testing"] <= {"corridor1", "corridor2", "deadend", "office"}


def test_labels_agree_with_the_recorded_poses(dataset):
    for exp in _experiments(dataset, "testing"):
        meta = json.loads((exp / "meta.json").read_text())
        world = named_world(meta["world"])
        poses = np.array(meta["pose"])
        assert len(meta["timestamps_ns"]) == len(poses) == len(meta["speed"])
        if meta["task"] == "steering":
            expert = ExpertPilot(world)
            relabelled = [expert.steering(Pose(*p)) for p in poses]
            recorded = np.loadtxt(exp / "sync_steering.txt", delimiter=",", skiprows=1, ndmin=2)
            np.testing.assert_allclose(recorded[:, 0], relabelled, atol=1e-3)
        else:
            ahead = distance_ahead(world, poses)
            np.testing.assert_allclose(meta["distance_ahead"], ahead, atol=1e-4)
            labels = np.loadtxt(exp / "labels.txt", ndmin=1)
            np.testing.assert_array_equal(labels, ahead < meta["collision_threshold_m"])


def test_same_seed_same_bytes_other_seed_other_data(dataset, tmp_path):
    _record(tmp_path / "again")
    _record(tmp_path / "other", seed=1)
    reference = _digest(dataset)
    assert _digest(tmp_path / "again") == reference
    other = _digest(tmp_path / "other")
    assert set(other.values()).isdisjoint(v for k, v in reference.items() if k.endswith(".jpg"))


# The tiny png recording at 64x48 of mulvprl before the recorder had options (commit 9e7e74c):
# every file but recording.json, png frames by their pixels (zlib's bytes may differ).
BEFORE_THE_OPTIONS = "6c0d03de7aaffefa8034b0ec0cc71c1ad87af3c4b9970f311240f8d612e4c935"


def content_digest(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file() and p.name != "recording.json":
            h.update(str(p.relative_to(root)).encode())
            png = p.suffix == ".png"
            h.update(cv2.imread(str(p), cv2.IMREAD_UNCHANGED).tobytes() if png else p.read_bytes())
    return h.hexdigest()


def test_legacy_options_record_what_mulvprl_recorded_before_them(tmp_path):
    legacy = replace(LEGACY_OPTIONS, scale="tiny", width=64, height=48, image_format="png")
    summary = record_dataset(tmp_path / "data", options=legacy, progress=False)
    assert content_digest(tmp_path / "data") == BEFORE_THE_OPTIONS
    recording = json.loads((tmp_path / "data" / "recording.json").read_text())
    assert recording["options"] == summary.options.as_dict()
    assert recording["key"] == summary.options.key
    assert recording["splits"]["training"]["collision_frames"] == 27
    assert "options:" not in summary.table()  # no lever differs from its default


def test_refuses_a_non_empty_folder_unless_told(dataset, tmp_path):
    out = tmp_path / "data"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(MulvprlError, match=str(out)):
        _record(out)
    assert (out / "keep.txt").read_text() == "mine"
    summary = _record(out, overwrite=True, image_format="png", pictures=True)
    assert not (out / "keep.txt").exists()
    assert next((out / "testing").glob("steer*/images/*.png"))
    assert (out / "pictures" / "contact_sheet.png").exists()
    assert (out / "pictures" / "map_corridor1.png").exists()
    assert summary.splits["training"].steering_frames == 30
    assert "| training |" in summary.table()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data"]  # no temporary folders left


def test_a_failed_recording_leaves_nothing_behind(tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(recorder_module, "_record_split", boom)
    with pytest.raises(RuntimeError):
        _record(tmp_path / "data")
    assert list(tmp_path.iterdir()) == []


def test_bad_arguments_are_user_errors(tmp_path):
    with pytest.raises(MulvprlError, match="scale"):
        record_dataset(tmp_path / "a", scale="huge", progress=False)
    with pytest.raises(MulvprlError, match="image_format"):
        record_dataset(tmp_path / "a", scale="tiny", image_format="bmp", progress=False)


def test_the_cli_records_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "cli"
    cmd = [sys.executable, "-m", "mulvprl.apps.simulate", f"out={out}", "scale=tiny"]
    cmd += ["width=32", "height=24", "progress=false"]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, check=False)
    assert done.returncode == 0, done.stderr
    assert "| testing |" in done.stdout
    assert sorted(p.name for p in out.iterdir()) == sorted([*SPLITS, "recording.json"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cli"]  # no Hydra run folder
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, check=False)
    assert again.returncode == 1
    assert again.stderr.strip().count("\n") == 0 and "not empty" in again.stderr


def test_the_cli_takes_the_recorder_options(tmp_path, capsys):
    out = tmp_path / "cli"
    overrides = [f"out={out}", "scale=tiny", "width=32", "height=24", "progress=false"]
    levers = ["free_view_share=0.5", "collision_label=ttc", "randomise={brightness:0.2}"]
    simulate.main.__wrapped__(compose_app("simulate", *overrides, *levers))
    options = json.loads((out / "recording.json").read_text())["options"]
    assert (options["free_view_share"], options["collision_label"]) == (0.5, "ttc")
    assert options["randomise"]["brightness"] == 0.2 and options["randomise"]["contrast"] == 0.0
    table = capsys.readouterr().out
    assert "options: collision_label=ttc free_view_share=0.5 randomise.brightness=0.2" in table
    with pytest.raises(SystemExit):
        simulate.main.__wrapped__(compose_app("simulate", *overrides, "free_view_share=3"))
    assert "free_view_share=3: expected a number in [0.0, 1.0]" in capsys.readouterr().err
