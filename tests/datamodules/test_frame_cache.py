import os
import pickle
from pathlib import Path

import cv2
import numpy as np
import pytest
from layout_fixtures import frame_id

from mulvprl.datamodules import FrameCache, Preprocess, open_frame_cache, read_split
from mulvprl.errors import DatasetError

PRE = Preprocess(32, 24)


def _open(root: Path, cache: Path) -> FrameCache:
    return open_frame_cache(read_split(root, "training"), PRE, cache, root / "training", threads=2)


def _finished(cache: Path) -> list[Path]:
    return [p for p in cache.glob("*/*") if not p.name.startswith(".")]


def test_frames_in_order_with_offsets(dataset_root: Path, tmp_path: Path) -> None:
    cache = _open(dataset_root, tmp_path / "cache")
    assert isinstance(cache.frames, np.memmap)
    assert cache.frames.shape == (30, 24, 32)
    assert cache.frames.dtype == np.uint8
    assert cache.names == ["collision001", "steer001", "steer002"]
    np.testing.assert_array_equal(cache.offsets, [0, 10, 22])
    np.testing.assert_array_equal(cache.lengths, [10, 12, 8])
    assert [frame_id(f) for f in cache.frames] == list(range(30))


def test_second_open_reuses_the_cache_without_decoding(
    dataset_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    first = _open(dataset_root, tmp_path / "cache")
    monkeypatch.setattr(cv2, "imread", lambda *a, **k: pytest.fail("decoded again"))
    second = _open(dataset_root, tmp_path / "cache")
    assert second.folder == first.folder
    np.testing.assert_array_equal(second.frames, first.frames)


def test_touched_frame_rebuilds_with_a_warning(dataset_root: Path, tmp_path: Path) -> None:
    first = _open(dataset_root, tmp_path / "cache")
    frame = read_split(dataset_root, "training")[1].frames[3]
    cv2.imwrite(str(frame), np.full((48, 64), 250, np.uint8))
    os.utime(frame, ns=(1, 10**18))
    with pytest.warns(UserWarning, match=r"training: frame cache .* no longer matches"):
        second = _open(dataset_root, tmp_path / "cache")
    assert second.folder != first.folder
    assert second.frames[13].min() == 250
    assert _finished(tmp_path / "cache") == [second.folder]  # the stale one is gone


def test_damaged_index_is_rebuilt(dataset_root: Path, tmp_path: Path) -> None:
    first = _open(dataset_root, tmp_path / "cache")
    (first.folder / "index.json").write_text("{trunc")
    with pytest.warns(UserWarning, match=r"no longer matches"):
        again = _open(dataset_root, tmp_path / "cache")
    assert again.folder == first.folder
    assert [frame_id(f) for f in again.frames] == list(range(30))


def test_interrupted_build_is_never_taken_for_a_finished_one(
    dataset_root: Path, tmp_path: Path
) -> None:
    bad = read_split(dataset_root, "training")[2].frames[4]
    good = bad.read_bytes()
    bad.write_bytes(good[:20])
    with pytest.raises(DatasetError, match=rf"{bad.name}: (cannot decode image|truncated JPEG)"):
        _open(dataset_root, tmp_path / "cache")
    assert list((tmp_path / "cache").glob("*/*")) == []  # no partial folder left behind
    bad.write_bytes(good)
    assert [frame_id(f) for f in _open(dataset_root, tmp_path / "cache").frames] == list(range(30))


def test_pickling_drops_the_map_and_reopens_it(dataset_root: Path, tmp_path: Path) -> None:
    cache = _open(dataset_root, tmp_path / "cache")
    _ = cache.frames
    state = pickle.dumps(cache)
    assert len(state) < 10_000  # the frames themselves never travel to workers
    clone = pickle.loads(state)
    np.testing.assert_array_equal(clone.frames, cache.frames)


def test_only_touched_mtime_also_invalidates(dataset_root: Path, tmp_path: Path) -> None:
    first = _open(dataset_root, tmp_path / "cache")
    frame = read_split(dataset_root, "training")[0].frames[0]
    os.utime(frame, ns=(1, frame.stat().st_mtime_ns + 1))
    with pytest.warns(UserWarning, match=r"no longer matches"):
        assert _open(dataset_root, tmp_path / "cache").folder != first.folder


def test_truncated_jpeg_stops_the_build_naming_it(tmp_path: Path) -> None:
    from layout_fixtures import frame_image, write_experiment

    paths = write_experiment(tmp_path / "training" / "steer1", [0.0, 0.1, 0.2], "steer", 0)
    jpg = paths[1].with_suffix(".jpg")
    cv2.imwrite(str(jpg), frame_image(1))
    paths[1].unlink()
    jpg.write_bytes(jpg.read_bytes()[:-200])
    with pytest.raises(DatasetError, match=rf"{jpg.name}: truncated JPEG"):
        _open(tmp_path, tmp_path / "cache")
    assert _finished(tmp_path / "cache") == []
    assert not (tmp_path / "cache").exists()  # the first build failed: no empty cache folder
