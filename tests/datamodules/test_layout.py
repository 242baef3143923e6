import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
from layout_fixtures import COLL_A, NS_BASE, STEER_A, write_experiment

from mulvprl.datamodules import read_split
from mulvprl.errors import DatasetError
from mulvprl.tasks import COLL, STEER


def test_parses_experiments_in_name_order_with_tasks_and_labels(dataset_root: Path) -> None:
    trajectories = read_split(dataset_root, "training")
    assert [t.name for t in trajectories] == ["collision001", "steer001", "steer002"]
    assert [t.task for t in trajectories] == [COLL, STEER, STEER]
    assert [len(t) for t in trajectories] == [10, 12, 8]
    np.testing.assert_allclose(trajectories[0].labels, COLL_A)
    # The `#` header row is skipped, column 0 is the steering value.
    np.testing.assert_allclose(trajectories[1].labels, STEER_A, rtol=1e-6)
    assert all(t.labels.dtype == np.float32 for t in trajectories)


def test_frames_sort_by_integer_not_string_and_ignore_other_files(dataset_root: Path) -> None:
    steer, coll = read_split(dataset_root, "training")[1], read_split(dataset_root, "training")[0]
    stamps = [int(p.stem) for p in steer.frames]
    assert stamps == [NS_BASE + 4 * i for i in range(12)]
    assert stamps != sorted(stamps, key=str)  # the fixture really crosses a digit count
    assert [p.name for p in coll.frames][:3] == ["frame_1.jpg", "frame_2.png", "frame_3.JPG"]
    assert coll.frames[-1].name == "frame_10.jpg"
    assert all(p.suffix.lower() in {".png", ".jpg", ".jpeg"} for p in steer.frames + coll.frames)


def test_missing_split_folder(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match=r"training: split folder not found"):
        read_split(tmp_path, "training")


def test_empty_split_folder(tmp_path: Path) -> None:
    (tmp_path / "testing").mkdir()
    (tmp_path / "testing" / "README").write_text("x")
    with pytest.raises(DatasetError, match=r"testing: split folder is empty"):
        read_split(tmp_path, "testing")


def test_experiment_without_images(tmp_path: Path) -> None:
    (tmp_path / "training" / "steer007").mkdir(parents=True)
    with pytest.raises(DatasetError, match=r"steer007: experiment has no images/ folder"):
        read_split(tmp_path, "training")


def test_experiment_without_label_file(tmp_path: Path) -> None:
    write_experiment(tmp_path / "training" / "steer007", [0.0, 0.1], "steer", 0)
    (tmp_path / "training" / "steer007" / "sync_steering.txt").unlink()
    with pytest.raises(DatasetError, match=r"steer007: no label file \(expected sync_steering"):
        read_split(tmp_path, "training")


def test_zero_images(tmp_path: Path) -> None:
    write_experiment(tmp_path / "training" / "collision3", [0, 1], "coll", 0)
    for p in (tmp_path / "training" / "collision3" / "images").iterdir():
        p.unlink()
    with pytest.raises(DatasetError, match=r"collision3/images: no \.png/\.jpg/\.jpeg frames"):
        read_split(tmp_path, "training")


def test_label_rows_differ_from_frames(tmp_path: Path) -> None:
    write_experiment(tmp_path / "training" / "steer1", [0.0, 0.1, 0.2], "steer", 0)
    (tmp_path / "training" / "steer1" / "images" / f"{NS_BASE + 100}.png").write_bytes(
        (tmp_path / "training" / "steer1" / "images" / f"{NS_BASE}.png").read_bytes()
    )
    with pytest.raises(DatasetError, match=r"steer1/sync_steering.txt: 3 label rows but 4 frames"):
        read_split(tmp_path, "training")


@pytest.mark.parametrize(
    ("task", "text", "expected"),
    [
        # Line numbers are the file's own: the header and blank lines count.
        ("steer", "# h\n0.1,0\nabc,0\n", r"sync_steering.txt: line 3 column 0 is 'abc'"),
        ("steer", "# h\n0.1,0\n\nnan,0\n", r"sync_steering.txt: line 4 column 0 is 'nan'"),
        ("coll", "0\n2\n", r"labels.txt: line 2 collision label is 2 \(expected 0 or 1\)"),
        ("coll", "0 5\n- 1\n", r"labels.txt: line 2 column 0 is '-' \(expected a number\)"),
        # DroNet's steering files are comma-separated, its collision files whitespace-separated.
        ("steer", "# h\n0.1\t0\n", r"line 2 column 0 is '0.1\\t0' \(expected comma-separated"),
        ("steer", "# h\n0.1 0\n", r"line 2 .*\(expected comma-separated values, the label first"),
        ("coll", "0,5\n1,2\n", r"labels.txt: line 1 .*\(expected whitespace-separated values"),
    ],
)
def test_bad_label_values(tmp_path: Path, task: str, text: str, expected: str) -> None:
    folder = tmp_path / "training" / "exp"
    write_experiment(folder, [0, 0], task, 0)
    name = "sync_steering.txt" if task == "steer" else "labels.txt"
    (folder / name).write_text(text)
    with pytest.raises(DatasetError, match=expected):
        read_split(tmp_path, "training")


def test_large_steering_only_warns_with_the_count(tmp_path: Path) -> None:
    write_experiment(tmp_path / "training" / "HMB_1", [0.2, 1.57, -1.6], "steer", 0)
    with pytest.warns(UserWarning, match=r"HMB_1/sync_steering.txt: 2 steering values"):
        (trajectory,) = read_split(tmp_path, "training")
    np.testing.assert_allclose(trajectory.labels, [0.2, 1.57, -1.6], rtol=1e-6)


def test_frame_name_without_integer(tmp_path: Path) -> None:
    folder = tmp_path / "training" / "steer1"
    paths = write_experiment(folder, [0.0, 0.1], "steer", 0)
    shutil.move(paths[1], folder / "images" / "last.png")
    with pytest.raises(DatasetError, match=r"last.png: frame name holds no integer"):
        read_split(tmp_path, "training")


def test_text_after_the_label_warns_once_naming_the_file(tmp_path: Path) -> None:
    """SPEC reads column 0; DroNet's files carry more (numeric) columns, which pass silently."""
    folder = tmp_path / "training" / "steer1"
    write_experiment(folder, [0.0, 0.1, 0.2], "steer", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_split(tmp_path, "training")  # "y,0.0,1.0" rows: no warning
    (folder / "sync_steering.txt").write_text("# h\n0.12,abc\n0.1,0\n0.2,xyz\n")
    with pytest.warns(UserWarning) as caught:
        (trajectory,) = read_split(tmp_path, "training")
    assert [str(w.message) for w in caught] == [
        f"{folder / 'sync_steering.txt'}: line 2 column 1 is 'abc', not a number (only column 0, "
        "the label, is read; check that this is the label file)"
    ]
    np.testing.assert_allclose(trajectory.labels, [0.12, 0.1, 0.2], rtol=1e-6)
