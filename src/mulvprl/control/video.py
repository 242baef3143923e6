"""Run a policy over recorded footage (a video file or a folder of images), as it would fly."""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from mulvprl.control.controller import Command, Controller
from mulvprl.control.recording import VideoWriter, annotate_frame
from mulvprl.control.streaming import Policy, Prediction
from mulvprl.datamodules.images import read_grey
from mulvprl.errors import DatasetError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp")


def _frame_key(path: Path) -> tuple[int, str]:
    """Images are ordered by the first integer in their name (timestamps, frame numbers)."""
    match = re.search(r"\d+", path.stem)
    return (int(match.group()) if match else -1, path.name)


def read_frames(source: str | Path) -> Iterator[np.ndarray]:
    """Greyscale uint8 frames, in order, from a video file or a folder of images."""
    source = Path(source)
    if source.is_dir():
        paths = sorted(
            (p for p in source.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES), key=_frame_key
        )
        if not paths:
            raise DatasetError(f"{source}: no {'/'.join(IMAGE_SUFFIXES)} images in this folder")
        for path in paths:
            yield read_grey(path)
        return
    if not source.is_file():
        raise DatasetError(f"{source}: no such video file or image folder")
    capture = cv2.VideoCapture(str(source))
    if not capture.isOpened():
        raise DatasetError(f"{source}: OpenCV cannot open this video")
    try:
        ok, frame = capture.read()
        if not ok:
            raise DatasetError(f"{source}: the video has no readable frame")
        while ok:
            yield cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if frame.ndim == 3 else frame
            ok, frame = capture.read()
    finally:
        capture.release()


@dataclass(frozen=True)
class VideoStep:
    """The policy's prediction on one frame and the command Algorithm 2 would send."""

    frame: int
    prediction: Prediction
    command: Command


def run_on_frames(
    policy: Policy,
    frames: Iterator[np.ndarray],
    controller: Controller | None = None,
    annotated: VideoWriter | None = None,
) -> list[VideoStep]:
    """Stream `frames` through `policy` (and the controller); optionally write annotated video."""
    controller = controller or Controller()
    policy.reset()
    controller.reset()
    steps = []
    for i, frame in enumerate(frames):
        prediction = policy(frame)
        coll = 0.0 if prediction.coll_prob is None else prediction.coll_prob
        command = controller(prediction.steer, coll)
        steps.append(VideoStep(i, prediction, command))
        if annotated is not None:
            annotated.write(annotate_frame(frame, prediction, command))
    return steps


def write_predictions_csv(steps: list[VideoStep], path: Path, fps: float) -> None:
    """One row per frame: frame, time_s, steer, coll_prob, v_cmd_mps, yaw_rate_cmd_rps."""
    lines = ["frame,time_s,steer,coll_prob,v_cmd_mps,yaw_rate_cmd_rps"]
    for s in steps:
        coll = "" if s.prediction.coll_prob is None else f"{s.prediction.coll_prob:.6f}"
        lines.append(
            f"{s.frame},{s.frame / fps:.3f},{s.prediction.steer:.6f},{coll},"
            f"{s.command.forward_speed:.6f},{s.command.yaw_rate:.6f}"
        )
    Path(path).write_text("\n".join(lines) + "\n")
