"""mulvprl-fly: fly a trained policy, or a reference, closed-loop through a named world.

The run directory is deterministic per (policy or checkpoint, world, seed and other overrides),
so a multirun over systems × worlds × seeds is a Table-7 analogue that `mulvprl-compare` reads
(`mulvprl-compare outputs/flights --metrics flight/path_length_m flight/time_s ...`).
"""

from __future__ import annotations

import hashlib
import logging
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from mulvprl.apps.checkpoints import load_policy
from mulvprl.apps.cli import hydra_app
from mulvprl.apps.run_dir import discard_failed_start, register_resolvers, write_json_atomic
from mulvprl.control import (
    OUTCOMES,
    Controller,
    ControllerParams,
    ExpertReference,
    FlightLimits,
    Pilot,
    PolicyPilot,
    StraightReference,
    VideoWriter,
    Window,
    annotate_frame,
    draw_flight,
    fly,
)
from mulvprl.errors import MulvprlError, exit_on_user_error
from mulvprl.sim import CAMERA_RATE_HZ, Camera, named_world

log = logging.getLogger(__name__)
REFERENCES = ("expert", "straight")
POLICIES = ("model", *REFERENCES)
# `mulvprl-compare outputs/flights --metrics ...` with these gives the Table-7 analogue
TABLE_METRICS = (
    "flight/path_length_m",
    "flight/time_s",
    "flight/progress_m",
    "flight/reached_end",
    "flight/collision",
    "flight/trapped",
)


def fly_label(policy: str, ckpt: str | None, coll_ckpt: str | None = None) -> str:
    """A folder name per flying policy: the reference's name, or the checkpoint's run and a hash."""
    if policy != "model" or not ckpt:
        return str(policy)
    path = Path(str(ckpt))
    parts = [*path.parent.parent.parts[-3:], path.parent.name, path.stem]
    readable = re.sub(r"[^A-Za-z0-9._=+-]+", "_", "-".join(parts)).strip("_")[-80:]
    identity = f"{path.resolve()}|{Path(str(coll_ckpt)).resolve() if coll_ckpt else ''}"
    return f"{readable}-{hashlib.sha1(identity.encode()).hexdigest()[:8]}"


def register_fly_resolvers() -> None:
    register_resolvers()
    if not OmegaConf.has_resolver("fly_label"):
        OmegaConf.register_new_resolver("fly_label", fly_label)


register_fly_resolvers()


@dataclass(frozen=True)
class FlyingPilot:
    """What flies and what the flight record says about it."""

    pilot: Pilot
    system: str
    size: tuple[int, int]  # native camera size (W, H)
    streaming: bool
    window: Window | None = None  # the observed window of a trained policy (references: none)
    coll_window: Window | None = None


def build_pilot(cfg: DictConfig, world_name: str) -> FlyingPilot:
    """The pilot for `policy` / `ckpt`, its system name, camera size and observed windows."""
    if cfg.policy not in POLICIES:
        raise MulvprlError(f"policy={cfg.policy}: expected one of {', '.join(POLICIES)}")
    reference_size = (int(cfg.reference_data.width), int(cfg.reference_data.height))
    if cfg.policy == "expert":
        expert = ExpertReference(named_world(world_name))
        return FlyingPilot(expert, "expert", reference_size, False)
    if cfg.policy == "straight":
        return FlyingPilot(StraightReference(), "straight", reference_size, False)
    if not cfg.ckpt:
        raise MulvprlError("ckpt: required with policy=model (or use policy=expert|straight)")
    loaded = load_policy(cfg.ckpt, cfg.coll_ckpt, cfg.warmup, cfg.streaming)
    return FlyingPilot(
        PolicyPilot(loaded.policy),
        loaded.system,
        loaded.frame_size,
        loaded.streaming,
        loaded.window,
        loaded.coll_window,
    )


def run_flight(cfg: DictConfig, run_dir: Path) -> dict[str, Any]:
    """Fly once; write flight.json, flight.png, metrics.json (and a video); return the metrics."""
    torch.set_num_threads(int(cfg.threads))
    cv2.setNumThreads(1)
    world = named_world(cfg.world)
    flying = build_pilot(cfg, cfg.world)
    pilot, system = flying.pilot, flying.system
    width = int(cfg.camera.width or flying.size[0])
    height = int(cfg.camera.height or flying.size[1])
    camera = Camera(width=width, height=height, noise_std=float(cfg.camera.noise_std))
    # one frame, prediction and command per camera period: the controller's dt
    frame_period = 1.0 / CAMERA_RATE_HZ
    controller = Controller(ControllerParams(**cfg.controller), dt=frame_period)
    limits = FlightLimits(**cfg.limits)
    run_dir.mkdir(parents=True, exist_ok=True)

    writer = None
    if cfg.video:
        if cfg.video not in ("mp4", "gif"):
            raise MulvprlError(f"video={cfg.video}: expected null, mp4 or gif")
        writer = VideoWriter(run_dir / f"camera.{cfg.video}")
    try:
        on_frame = (
            None
            if writer is None
            else lambda frame, pred, cmd: writer.write(annotate_frame(frame, pred, cmd))
        )
        record = fly(world, pilot, controller, camera, int(cfg.seed), limits, cfg.noise, on_frame)
    finally:
        if writer is not None:
            writer.close()

    summary = record.summary()
    flight = {
        **record.to_json(),
        "system": system,
        "seed": int(cfg.seed),
        "camera": [width, height],
        "streaming": flying.streaming,
        "controller": {
            **OmegaConf.to_container(cfg.controller),
            "dt_s": controller.dt,
            "alpha_step": round(controller.alpha, 9),
        },
        # the frames the policy saw, [t-kn, ..., t]: n frames = n/CAMERA_RATE_HZ s apart
        "window": None if flying.window is None else flying.window.describe(frame_period),
        "coll_window": (
            None if flying.coll_window is None else flying.coll_window.describe(frame_period)
        ),
        "ckpt": cfg.ckpt,
        "coll_ckpt": cfg.coll_ckpt,
    }
    write_json_atomic(run_dir / "flight.json", flight)
    cv2.imwrite(str(run_dir / "flight.png"), draw_flight(world, record))
    metrics = {
        "system": system,
        "data": cfg.world,
        "seed": int(cfg.seed),
        "flight/outcome": record.outcome,
        **{f"flight/{k}": summary[k] for k in ("path_length_m", "time_s", "mean_speed_mps")},
        **{f"flight/{k}": summary[k] for k in ("progress_m", "min_clearance_m")},
        **{f"flight/{o}": float(record.outcome == o) for o in OUTCOMES},
    }
    write_json_atomic(run_dir / "metrics.json", metrics)
    return metrics


# What a flight writes into its run directory, removed again when it fails (no metrics.json).
FLIGHT_FILES = (".hydra", "flight.json", "flight.png", "camera.mp4", "camera.gif")


@hydra_app("fly")
def main(cfg: DictConfig) -> None:
    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    with exit_on_user_error():
        try:
            m = run_flight(cfg, run_dir)
        except Exception:
            # A failed flight is no row of mulvprl-compare (it used to be one with system None).
            own = [*FLIGHT_FILES, f"{hydra_cfg.job.name}.log"]
            discard_failed_start(run_dir, Path(cfg.paths.output_dir), own)
            raise
    print(
        f"{m['system']} in {m['data']} (seed {m['seed']}): {m['flight/outcome']} after "
        f"{m['flight/path_length_m']:.1f} m, {m['flight/time_s']:.1f} s -> {run_dir}"
    )


if __name__ == "__main__":
    main()
