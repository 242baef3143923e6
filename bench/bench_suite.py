"""The held-out suite for one model: every world flown in lockstep (one batched policy call per
step) against the same flights one by one, wall time and where it goes (render, policy, the rest).

    OMP_NUM_THREADS=2 .venv/bin/python bench/bench_suite.py [--ckpt PATH] [--threads 2]
        [--suite heldout] [--seed 0] [--skip-one-by-one]

Without --ckpt the model is MulVPRL as conf/experiment/mulvprl.yaml builds it at the simulator
data's 128×96, randomly initialised: its inference costs what a trained one's does, but it
flies differently (it wanders, is trapped after 20 s in most arrival worlds). So the script
also times `shadow`: the same model's inference on every frame while the expert flies, which
gives the suite's flights the full length a good policy flies them (the expert's), and so the
cost of flying a good checkpoint. Writes bench/results/suite.json and prints a Markdown table.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "2")  # before numpy/torch load their thread pools

import argparse
import json
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import torch
from hydra import compose, initialize_config_module
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import open_dict

import mulvprl.apps  # noqa: F401  (registers the config resolvers)
from mulvprl.checkpoints import load_trained
from mulvprl.control import (
    CameraPilots,
    Controller,
    ControllerParams,
    ExpertReference,
    PolicyPilot,
    Prediction,
    StreamingPolicy,
    fly,
    fly_suite,
    policy_from_trained,
    suite_flights,
)
from mulvprl.sim import Camera, Pose, flight_suite

RESULTS = Path(__file__).resolve().parent / "results" / "suite.json"


class Timed:
    """Wraps a callable and adds up the seconds spent in it."""

    def __init__(self, inner) -> None:
        self.inner, self.seconds, self.calls = inner, 0.0, 0

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.inner(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start
            self.calls += 1


class Shadow(CameraPilots):
    """The model infers every frame (its cost), the expert of each flight flies (its length)."""

    def __init__(self, policy: StreamingPolicy, experts: Sequence[ExpertReference]) -> None:
        super().__init__(policy)
        self.experts = list(experts)

    def step(
        self, frames: Sequence[np.ndarray], poses: Sequence[Pose], streams: Sequence[int]
    ) -> list[Prediction]:
        self.policy.step(frames, streams)
        return [self.experts[s](f, p) for f, p, s in zip(frames, poses, streams, strict=True)]


def random_mulvprl() -> tuple[torch.nn.Module, dict]:
    """The final stage of conf/experiment/mulvprl.yaml at data=sim (128×96), random weights."""
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose("train", overrides=["experiment=mulvprl"], return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    with open_dict(cfg):
        del cfg["hydra"]
    torch.manual_seed(0)
    module = instantiate(cfg.stages[list(cfg.stages)[-1]].module).eval()
    return module, dict(cfg.data)


def load_average() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        return next(
            line.split(":", 1)[1].strip() for line in out.splitlines() if "Model name" in line
        )
    except (OSError, subprocess.CalledProcessError, StopIteration):
        return "unknown"


def lockstep(flights, module, data, camera: Camera, shadow: bool) -> dict:
    policy = policy_from_trained(module, data, streams=len(flights))
    step = Timed(policy.step)
    policy.step = step  # the batched call, timed
    pilot = Shadow(policy, [ExpertReference(f.world) for f in flights]) if shadow else None
    render = Timed(camera.render)
    camera.render = render
    start = time.perf_counter()
    records = fly_suite(flights, pilot or CameraPilots(policy), camera, ControllerParams())
    wall = time.perf_counter() - start
    del camera.render
    steps = sum(len(r.poses) - 1 for r in records)
    return {
        "wall_s": round(wall, 2),
        "flights": len(records),
        "frames": steps,
        "batched_calls": step.calls,
        "frames_per_s": round(steps / wall, 1),
        "render_s": round(render.seconds, 2),
        "policy_s": round(step.seconds, 2),
        "rest_s": round(wall - render.seconds - step.seconds, 2),
        "outcomes": _outcomes(records),
        "records": records,
    }


def one_by_one(flights, module, data, camera: Camera, shadow: bool) -> dict:
    policy = policy_from_trained(module, data)
    step = Timed(policy.step)
    policy.step = step
    render = Timed(camera.render)
    camera.render = render
    records = []
    start = time.perf_counter()
    for f in flights:
        pilot = _ShadowPilot(policy, ExpertReference(f.world)) if shadow else PolicyPilot(policy)
        records.append(
            fly(
                f.world,
                pilot,
                Controller(),
                camera,
                f.seed,
                scoring=f.scoring,
                stop_at_end=f.stop_at_end,
            )
        )
    wall = time.perf_counter() - start
    del camera.render
    steps = sum(len(r.poses) - 1 for r in records)
    return {
        "wall_s": round(wall, 2),
        "flights": len(records),
        "frames": steps,
        "frames_per_s": round(steps / wall, 1),
        "render_s": round(render.seconds, 2),
        "policy_s": round(step.seconds, 2),
        "rest_s": round(wall - render.seconds - step.seconds, 2),
        "outcomes": _outcomes(records),
        "records": records,
    }


class _ShadowPilot:
    def __init__(self, policy: StreamingPolicy, expert: ExpertReference) -> None:
        self.policy, self.expert = policy, expert

    def reset(self) -> None:
        self.policy.reset()

    def __call__(self, frame: np.ndarray, pose: Pose) -> Prediction:
        self.policy(frame)
        return self.expert(frame, pose)


def _outcomes(records) -> dict[str, int]:
    names, counts = np.unique([r.outcome for r in records], return_counts=True)
    return {str(n): int(c) for n, c in zip(names, counts, strict=True)}


def _same(a: dict, b: dict) -> bool:
    """Do the two ways fly the same flights (bit for bit when the expert flies)?"""
    return all(
        np.array_equal(x.poses, y.poses) for x, y in zip(a["records"], b["records"], strict=True)
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ckpt", help="a mulvprl-train checkpoint (default: random MulVPRL)")
    parser.add_argument("--suite", default="heldout")
    parser.add_argument("--seed", type=int, default=0, help="the flight seed")
    parser.add_argument("--threads", type=int, default=2, help="torch threads")
    parser.add_argument("--skip-one-by-one", action="store_true")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results JSON")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cv2.setNumThreads(1)
    if args.ckpt:
        trained = load_trained(args.ckpt)
        module, data = trained.module, dict(trained.config.data)
    else:
        module, data = random_mulvprl()
    flights = suite_flights(flight_suite(args.suite), [args.seed])
    camera = Camera(width=int(data["width"]), height=int(data["height"]), noise_std=2.0)
    result: dict = {
        "command": f"OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']} python bench/bench_suite.py"
        + (f" --ckpt {args.ckpt}" if args.ckpt else "")
        + f" --suite {args.suite} --seed {args.seed} --threads {args.threads}"
        + (" --skip-one-by-one" if args.skip_one_by_one else ""),
        "machine": f"{cpu_model()}, {os.cpu_count()} cores",
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "torch_threads": torch.get_num_threads(),
        "model": args.ckpt or "MulVPRL (conf/experiment/mulvprl.yaml), random weights",
        "frame_size": [camera.width, camera.height],
        "suite": args.suite,
        "flights": len(flights),
        "load_average_before": load_average(),
    }
    runs = {}
    for shadow in (False, True):
        label = "shadow" if shadow else "model"
        runs[f"{label}_lockstep"] = lockstep(flights, module, data, camera, shadow)
        if not args.skip_one_by_one:
            runs[f"{label}_one_by_one"] = one_by_one(flights, module, data, camera, shadow)
            if shadow:  # the expert flies: the same flights bit for bit
                result["shadow_same_flights"] = _same(
                    runs["shadow_lockstep"], runs["shadow_one_by_one"]
                )
    result["load_average_after"] = load_average()
    result |= {k: {x: y for x, y in v.items() if x != "records"} for k, v in runs.items()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    before, after = result["load_average_before"], result["load_average_after"]
    print(f"{result['machine']}; load average {before} -> {after}")
    print("| run | flights | frames | wall s | frames/s | render s | policy s | rest s |")
    print("|---|--:|--:|--:|--:|--:|--:|--:|")
    for name, r in runs.items():
        print(
            f"| {name} | {r['flights']} | {r['frames']} | {r['wall_s']} | {r['frames_per_s']} | "
            f"{r['render_s']} | {r['policy_s']} | {r['rest_s']} |"
        )


if __name__ == "__main__":
    main()
