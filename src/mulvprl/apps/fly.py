"""mulvprl-fly: fly a trained policy, or a reference, closed-loop through a named world, or
through every world of a held-out suite in lockstep (`suite=heldout`).

The run directory is deterministic per (policy or checkpoint, world or suite, seed and other
overrides), so a multirun over systems × worlds × seeds is a Table-7 analogue that
`mulvprl-compare` reads (`mulvprl-compare outputs/flights --metrics flight/path_length_m ...`),
and suite runs of several checkpoints of a system give its `suite/*` scores as mean ± std over
its training seeds.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from mulvprl.apps.cli import hydra_app
from mulvprl.checkpoints import coll_calibration, load_policy, load_trained, trained_model
from mulvprl.compare.runs import TRAINING_VARIANT, training_variant
from mulvprl.control import (
    OUTCOMES,
    BatchPilot,
    CameraPilots,
    Controller,
    ControllerParams,
    ExpertReference,
    FlightLimits,
    FlightRecord,
    FlightSpec,
    Pilot,
    PolicyPilot,
    StraightReference,
    VideoWriter,
    Window,
    annotate_frame,
    draw_flight,
    draw_suite,
    fly,
    fly_suite,
    flying_policy,
    reference_pilots,
    suite_flights,
    suite_metrics,
    suite_scores,
)
from mulvprl.errors import MulvprlError, exit_on_user_error
from mulvprl.run_dir import (
    METRICS_FILE,
    discard_failed_start,
    write_json_atomic,
)
from mulvprl.sim import CAMERA_RATE_HZ, Camera, flight_suite, named_world, suite_manifest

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

# `mulvprl-compare outputs/flights --metrics ...` with these gives the suite's headline scores
SUITE_METRICS = (
    "suite/success",
    "suite/success_lo",
    "suite/success_hi",
    "suite/progress",
    "suite/collisions_per_km",
    "suite/trapped_rate",
    "suite/mean_speed",
)


@dataclass(frozen=True)
class FlyingPilot:
    """What flies and what the flight record says about it."""

    pilot: Pilot
    system: str
    size: tuple[int, int]  # native camera size (W, H)
    streaming: bool
    window: Window | None = None  # the observed window of a trained policy (references: none)
    coll_window: Window | None = None
    calibration: dict[str, Any] | None = None  # the collision head's temperature and its source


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
    calibration = cfg.get("calibration", "auto")
    loaded = load_policy(cfg.ckpt, cfg.coll_ckpt, cfg.warmup, cfg.streaming, 1, calibration)
    return FlyingPilot(
        PolicyPilot(loaded.policy),
        loaded.system,
        loaded.frame_size,
        loaded.streaming,
        loaded.window,
        loaded.coll_window,
        loaded.calibration,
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
        # p_coll = sigmoid(logit / temperature); applied: a calibration file's T was used
        "calibration": flying.calibration,
    }
    write_json_atomic(run_dir / "flight.json", flight)
    cv2.imwrite(str(run_dir / "flight.png"), draw_flight(world, record))
    metrics = {
        "system": system,
        "data": cfg.world,
        "seed": int(cfg.seed),
        TRAINING_VARIANT: flown_variant(cfg),
        "flight/outcome": record.outcome,
        **{f"flight/{k}": summary[k] for k in ("path_length_m", "time_s", "mean_speed_mps")},
        **{f"flight/{k}": summary[k] for k in ("progress_m", "min_clearance_m")},
        **{f"flight/{o}": float(record.outcome == o) for o in OUTCOMES},
    }
    write_json_atomic(run_dir / "metrics.json", metrics)
    return metrics


SUITE_FILES = ("manifest.json", "flights.jsonl", "scores.json", "suite.png")


def flown_variant(cfg: DictConfig) -> str:
    """The flown checkpoint's training overrides other than its seed ("" for the references), so
    that mulvprl-compare keeps flights of differently trained models apart."""
    return training_variant(Path(cfg.ckpt)) if cfg.policy == "model" and cfg.ckpt else ""


def suite_data(name: str, manifest_hash: str, seeds: Sequence[int]) -> str:
    """metrics.json's `data` of a suite run: the suite, its worlds' hash and the flight seeds,
    so that mulvprl-compare never averages runs that flew different flights."""
    return f"{name}@{manifest_hash[:8]}/seeds={','.join(str(s) for s in seeds)}"


@dataclass(frozen=True)
class SuitePilot:
    """What flies a suite and what its manifest says about it."""

    pilot: BatchPilot
    system: str
    size: tuple[int, int]  # native camera size (W, H)
    streaming: bool
    training_seed: int | None = None  # the checkpoint's run config's seed (references: none)
    window: Window | None = None
    coll_window: Window | None = None
    calibration: dict[str, Any] | None = None  # the collision head's temperature and its source


def build_suite_pilot(cfg: DictConfig, flights: Sequence[FlightSpec]) -> SuitePilot:
    """The batch pilot of `policy` / `ckpt` for the suite's flights (`streams` of them at once)."""
    if cfg.policy not in POLICIES:
        raise MulvprlError(f"policy={cfg.policy}: expected one of {', '.join(POLICIES)}")
    if cfg.policy in REFERENCES:
        size = (int(cfg.reference_data.width), int(cfg.reference_data.height))
        return SuitePilot(reference_pilots(cfg.policy, flights), str(cfg.policy), size, False)
    if not cfg.ckpt:
        raise MulvprlError("ckpt: required with policy=model (or use policy=expert|straight)")
    streams = len(flights) if cfg.streams is None else int(cfg.streams)
    if streams < 1:
        raise MulvprlError(f"streams={cfg.streams}: expected null (all flights) or >= 1")
    trained = load_trained(cfg.ckpt)
    coll = trained_model(load_trained(cfg.coll_ckpt), "coll_ckpt") if cfg.coll_ckpt else None
    calibration = coll_calibration(cfg.get("calibration", "auto"), cfg.coll_ckpt or cfg.ckpt)
    loaded = flying_policy(
        trained_model(trained, "ckpt"),
        coll,
        cfg.warmup,
        cfg.streaming,
        streams,
        calibration["temperature"],
    )
    seed = trained.config.get("seed")
    return SuitePilot(
        CameraPilots(loaded.policy),
        loaded.system,
        loaded.frame_size,
        loaded.streaming,
        seed if isinstance(seed, int) and not isinstance(seed, bool) else None,
        loaded.window,
        loaded.coll_window,
        calibration,
    )


def _described(window: Window | None) -> dict[str, float | int] | None:
    return None if window is None else window.describe(1.0 / CAMERA_RATE_HZ)


def run_suite(cfg: DictConfig, run_dir: Path) -> dict[str, Any]:
    """Fly every world of `suite` × `flight_seeds` in lockstep; write manifest.json,
    flights.jsonl, scores.json, suite.png and metrics.json (last); return the metrics."""
    torch.set_num_threads(int(cfg.threads))
    cv2.setNumThreads(1)
    if cfg.video:
        raise MulvprlError("video: one flight's camera; not with suite= (fly that world alone)")
    seeds = [int(s) for s in cfg.flight_seeds]
    if len(set(seeds)) != len(seeds):
        raise MulvprlError(f"flight_seeds={seeds}: expected distinct seeds")
    suite = flight_suite(str(cfg.suite))
    flights = suite_flights(suite, seeds)
    flying = build_suite_pilot(cfg, flights)
    system, training_seed = flying.system, flying.training_seed
    width = int(cfg.camera.width or flying.size[0])
    height = int(cfg.camera.height or flying.size[1])
    camera = Camera(width=width, height=height, noise_std=float(cfg.camera.noise_std))
    controller = ControllerParams(**cfg.controller)
    limits = FlightLimits(**cfg.limits)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / METRICS_FILE).unlink(missing_ok=True)  # a failed rerun leaves no stale results
    worlds = suite_manifest(suite)
    manifest = {
        "suite": str(cfg.suite),
        **worlds,
        "flight_seeds": seeds,
        "policy": str(cfg.policy),
        "system": system,
        "ckpt": cfg.ckpt,
        "coll_ckpt": cfg.coll_ckpt,
        "training_seed": training_seed,
        "camera": [width, height],
        "noise": bool(cfg.noise),
        "streaming": flying.streaming,
        "controller": {
            **OmegaConf.to_container(cfg.controller),
            "dt_s": 1.0 / CAMERA_RATE_HZ,
            "alpha_step": round(controller.alpha_step(1.0 / CAMERA_RATE_HZ), 9),
        },
        "window": _described(flying.window),
        "coll_window": _described(flying.coll_window),
        "calibration": flying.calibration,
        "limits": OmegaConf.to_container(cfg.limits),
    }
    write_json_atomic(run_dir / "manifest.json", manifest)

    def done(index: int, record: FlightRecord) -> None:
        log.info(
            "%s seed %d: %s after %.1f m, %.1f s",
            record.world,
            record.seed,
            record.outcome,
            record.path_length_m,
            record.time_s,
        )

    records = fly_suite(flights, flying.pilot, camera, controller, limits, cfg.noise, on_done=done)
    rows = [{**r.summary(), "kind": f.kind} for f, r in zip(flights, records, strict=True)]
    with open(run_dir / "flights.jsonl", "w") as out:
        out.writelines(json.dumps(row) + "\n" for row in rows)
    scores = suite_scores(rows)
    write_json_atomic(run_dir / "scores.json", scores)
    n = len(seeds)  # suite_flights: world by world, every seed of a world in a row
    per_world = [records[i * n : (i + 1) * n] for i in range(len(suite))]
    cv2.imwrite(str(run_dir / "suite.png"), draw_suite([w.world for w in suite], per_world))
    metrics = {
        "system": system,
        "data": suite_data(str(cfg.suite), worlds["hash"], seeds),
        "seed": training_seed,
        TRAINING_VARIANT: flown_variant(cfg),
        "suite/name": str(cfg.suite),
        "suite/hash": worlds["hash"],
        "suite/flight_seeds": ",".join(str(s) for s in seeds),
        **suite_metrics(scores),
    }
    write_json_atomic(run_dir / METRICS_FILE, metrics)
    return metrics


# What a flight writes into its run directory, removed again when it fails (no metrics.json).
FLIGHT_FILES = (".hydra", "flight.json", "flight.png", "camera.mp4", "camera.gif", *SUITE_FILES)


@hydra_app("fly")
def main(cfg: DictConfig) -> None:
    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    with exit_on_user_error():
        try:
            m = (run_suite if cfg.suite else run_flight)(cfg, run_dir)
        except Exception:
            # A failed flight is no row of mulvprl-compare (it used to be one with system None).
            own = [*FLIGHT_FILES, f"{hydra_cfg.job.name}.log"]
            discard_failed_start(run_dir, Path(cfg.paths.output_dir), own)
            raise
    if cfg.suite:
        print(
            f"{m['system']} on suite {m['suite/name']} ({m['suite/flights']} flights): success "
            f"{m['suite/success']:.0%} [{m['suite/success_lo']:.0%}, {m['suite/success_hi']:.0%}],"
            f" progress {m['suite/progress']:.0%}, trapped {m['suite/trapped_rate']:.0%} "
            f"-> {run_dir}"
        )
        return
    print(
        f"{m['system']} in {m['data']} (seed {m['seed']}): {m['flight/outcome']} after "
        f"{m['flight/path_length_m']:.1f} m, {m['flight/time_s']:.1f} s -> {run_dir}"
    )


if __name__ == "__main__":
    main()
