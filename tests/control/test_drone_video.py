"""The real-drone boundary with a fake driver, and the policy run over recorded footage."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from mulvprl.control import (
    STOP,
    Command,
    Prediction,
    VideoWriter,
    read_frames,
    run_drone,
    run_on_frames,
    write_predictions_csv,
)
from mulvprl.errors import DatasetError


class FakeDriver:
    """Serves frames, records what the policy sent; `fail_at` raises inside send()."""

    def __init__(self, n: int, fail_at: int | None = None) -> None:
        self.frames = [np.full((12, 16), i, np.uint8) for i in range(n)]
        self.sent: list[Command] = []
        self.stopped = 0
        self.fail_at = fail_at

    def read(self) -> np.ndarray | None:
        return self.frames.pop(0) if self.frames else None

    def send(self, command: Command) -> None:
        if self.fail_at is not None and len(self.sent) == self.fail_at:
            self.fail_at = None
            raise ConnectionError("radio link lost")
        self.sent.append(command)

    def stop(self) -> None:
        self.stopped += 1


class LeftIfBright:
    """Steers left (+) in proportion to the mean grey level; never predicts a collision."""

    def __init__(self) -> None:
        self.seen = 0

    def reset(self) -> None:
        self.seen = 0

    def __call__(self, frame: np.ndarray) -> Prediction:
        self.seen += 1
        return Prediction(steer=float(frame.mean()) / 4.0, coll_prob=0.0)


def test_drone_loop_sends_algorithm_2_commands_and_stops() -> None:
    driver = FakeDriver(5)
    steps = run_drone(driver, LeftIfBright())
    assert steps == 5
    assert driver.sent[-1] == STOP and driver.stopped == 1
    flown = driver.sent[:-1]
    assert [c.yaw_rate for c in flown] == pytest.approx(
        [math.radians(40.0) * min(i / 4.0, 1.0) for i in range(5)]
    )
    # the script's α = 0.2 per 0.2 s, applied per 0.1 s frame: 1 − √0.8 of V_max = 0.2
    assert flown[0].forward_speed == pytest.approx((1 - math.sqrt(0.8)) * 0.2)
    assert all(b.forward_speed > a.forward_speed for a, b in itertools.pairwise(flown))


def test_drone_is_stopped_after_an_error_and_at_max_steps() -> None:
    driver = FakeDriver(10, fail_at=2)
    with pytest.raises(ConnectionError):
        run_drone(driver, LeftIfBright())
    assert driver.sent[-1] == STOP and driver.stopped == 1
    driver = FakeDriver(10)
    assert run_drone(driver, LeftIfBright(), max_steps=3) == 3
    assert len(driver.sent) == 4 and driver.stopped == 1


def test_image_folder_is_read_in_numeric_order(tmp_path: Path) -> None:
    for i in (10, 2, 1):
        cv2.imwrite(str(tmp_path / f"frame_{i}.png"), np.full((12, 16), i, np.uint8))
    (tmp_path / "notes.txt").write_text("not an image")
    assert [int(f[0, 0]) for f in read_frames(tmp_path)] == [1, 2, 10]
    with pytest.raises(DatasetError, match="no such video"):
        list(read_frames(tmp_path / "missing"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match=r"no \.png"):
        list(read_frames(tmp_path / "empty"))


def test_video_run_writes_predictions_and_an_annotated_video(tmp_path: Path) -> None:
    source = tmp_path / "flight.mp4"
    with VideoWriter(source) as writer:
        for i in range(6):
            writer.write(np.full((48, 64, 3), 40 * i, np.uint8))
    frames = list(read_frames(source))
    assert len(frames) == 6 and frames[0].shape == (48, 64)
    out = tmp_path / "annotated.mp4"
    with VideoWriter(out) as annotated:
        steps = run_on_frames(LeftIfBright(), iter(frames), annotated=annotated)
    assert [s.frame for s in steps] == list(range(6))
    assert steps[-1].prediction.steer > steps[0].prediction.steer
    assert len(list(read_frames(out))) == 6
    write_predictions_csv(steps, tmp_path / "predictions.csv", fps=10.0)
    rows = (tmp_path / "predictions.csv").read_text().splitlines()
    assert rows[0].startswith("frame,time_s,steer,coll_prob")
    assert len(rows) == 7 and rows[2].startswith("1,0.100,")


def test_gif_is_written(tmp_path: Path) -> None:
    with VideoWriter(tmp_path / "a.gif", gif_every=2) as writer:
        for i in range(5):
            writer.write(np.full((12, 16, 3), 50 * i, np.uint8))
    assert (tmp_path / "a.gif").stat().st_size > 0
