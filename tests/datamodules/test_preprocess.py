from pathlib import Path

import cv2
import numpy as np
import pytest
from layout_fixtures import frame_id, frame_image

from mulvprl.datamodules import Preprocess
from mulvprl.errors import DatasetError, MulvprlError


def _write(path: Path, image: np.ndarray) -> Path:
    assert cv2.imwrite(str(path), image)
    return path


def test_hdin_resizes_colour_to_grey_without_crop(tmp_path: Path) -> None:
    path = _write(tmp_path / "1.jpg", frame_image(5))
    hdin = Preprocess(324, 244)
    out = hdin.apply(hdin.decode(path))
    assert out.shape == hdin.output_size == (244, 324)
    assert out.dtype == np.uint8
    assert frame_id(out) == 5


def test_dronet_resizes_then_crops_bottom_centre(tmp_path: Path) -> None:
    # A 640x480 image whose rows/columns encode their resized coordinate after a 2x downscale.
    rows = np.repeat(np.arange(240), 2)[:, None]
    cols = np.repeat(np.arange(320), 2)[None, :]
    image = ((rows + cols) % 256).astype(np.uint8)
    dronet = Preprocess(320, 240, crop=(40, 240, 60, 260))
    out = dronet.apply(image)
    assert out.shape == dronet.output_size == (200, 200)
    expected = ((np.arange(40, 240)[:, None] + np.arange(60, 260)[None, :]) % 256).astype(np.uint8)
    np.testing.assert_array_equal(out, expected)


def test_native_size_is_not_resampled() -> None:
    image = np.random.default_rng(0).integers(0, 256, (48, 64), dtype=np.uint8)
    np.testing.assert_array_equal(Preprocess(64, 48).apply(image), image)


def test_key_names_the_pixels() -> None:
    assert Preprocess(64, 48).key() == Preprocess(64, 48).key()
    keys = {
        Preprocess(64, 48).key(),
        Preprocess(48, 64).key(),
        Preprocess(64, 48, (0, 8, 0, 8)).key(),
    }
    assert len(keys) == 3


def test_crop_outside_the_image_is_refused() -> None:
    with pytest.raises(MulvprlError, match=r"crop: .* does not fit the resized 320x240 image"):
        Preprocess(320, 240, crop=(40, 260, 60, 260))


@pytest.mark.parametrize("cut", [0.5, 0.0])
def test_corrupt_or_truncated_image_names_the_file(tmp_path: Path, cut: float) -> None:
    good = _write(tmp_path / "7.jpg", frame_image(1))
    data = good.read_bytes()
    bad = tmp_path / "8.jpg"
    bad.write_bytes(data[: int(len(data) * cut)])
    with pytest.raises(DatasetError, match=r"8.jpg: (cannot decode image|truncated JPEG)"):
        Preprocess(64, 48).decode(bad)


def test_frames_of_different_sizes_in_one_experiment(tmp_path: Path) -> None:
    a = _write(tmp_path / "1.png", frame_image(0))
    b = _write(tmp_path / "2.png", frame_image(1, width=32, height=24))
    with pytest.raises(
        DatasetError, match=r"steer9: frames of different sizes, 64x48 .* and 32x24"
    ):
        list(Preprocess(32, 24).load_experiment([a, b], "steer9", chunk=1))


def test_load_experiment_keeps_order_across_chunks(tmp_path: Path) -> None:
    paths = [_write(tmp_path / f"{i}.png", frame_image(i)) for i in range(5)]
    chunks = list(Preprocess(32, 24).load_experiment(paths, "exp", chunk=2))
    assert [len(c) for c in chunks] == [2, 2, 1]
    assert [frame_id(f) for f in np.concatenate(chunks)] == [0, 1, 2, 3, 4]


@pytest.mark.parametrize("suffix", [".jpg", ".png"])
def test_truncated_frames_are_errors_naming_the_file(tmp_path: Path, suffix: str) -> None:
    image = np.random.default_rng(0).integers(0, 256, (48, 64), dtype=np.uint8)
    whole = _write(tmp_path / f"1{suffix}", image)
    np.testing.assert_array_equal(Preprocess(64, 48).decode(whole), cv2.imread(str(whole), 0))
    cut = tmp_path / f"2{suffix}"
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    # OpenCV itself decodes the first half and fills the rest with grey, naming no file.
    assert cv2.imread(str(cut), cv2.IMREAD_GRAYSCALE) is not None or suffix == ".png"
    with pytest.raises(DatasetError, match=rf"2\{suffix}: truncated"):
        Preprocess(64, 48).decode(cut)


def test_padding_after_the_jpeg_end_marker_is_accepted(tmp_path: Path) -> None:
    path = _write(tmp_path / "1.jpg", frame_image(3))
    path.write_bytes(path.read_bytes() + b"\x00" * 16)
    assert frame_id(Preprocess(64, 48).decode(path)) == 3


def test_corrupt_and_empty_files_are_named(tmp_path: Path) -> None:
    (tmp_path / "junk.jpg").write_bytes(b"this is not an image")
    (tmp_path / "empty.png").write_bytes(b"")
    for name in ("junk.jpg", "empty.png"):
        with pytest.raises(DatasetError, match=rf"{name}: cannot decode image"):
            Preprocess(64, 48).decode(tmp_path / name)
    with pytest.raises(DatasetError, match=r"missing.jpg: cannot read image"):
        Preprocess(64, 48).decode(tmp_path / "missing.jpg")
