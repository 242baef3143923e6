"""The paper protocol's throughput screen (docs/RESULTS.md): seconds per training iteration (batch
loading, step, logging) of every system's first trained stage and per evaluation batch, at the
protocol's settings (`protocol=sim`: 64x48, batch 48, the `small` recording), with the batches
per epoch that set the validation and test work. The step budget of conf/protocol/sim.yaml comes
from these numbers.

    flock /work/heavy.lock env OMP_NUM_THREADS=2 .venv/bin/python bench/bench_protocol.py

Writes bench/results/protocol.json (`--systems A B` replaces those rows). One system at a time,
in this process, through Lightning's own training loop (optimiser, loss, logging), without
validation or checkpoints.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import lightning.pytorch as pl
import torch
from hydra import compose, initialize_config_module
from hydra.utils import instantiate

import mulvprl.apps  # noqa: F401  (registers the config resolvers)
from mulvprl.allocator import keep_freed_memory
from mulvprl.compare.budget import job_seconds, protocol_seconds
from mulvprl.compare.results import MIRROR_SYSTEMS
from mulvprl.conf import __file__ as conf_init

OUT = Path(__file__).parent / "results" / "protocol.json"
SYSTEMS = sorted(p.stem for p in (Path(conf_init).parent / "experiment").glob("*.yaml"))


class BatchTimer(pl.Callback):
    """Wall seconds of every training and validation iteration: from one batch's end to the
    next one's, so loading the batch (num_workers=0: in this process) counts, as in a real run."""

    def __init__(self) -> None:
        self.train: list[float] = []
        self.val: list[float] = []
        self._last: float | None = None

    def _lap(self, laps: list[float]) -> None:
        now = time.perf_counter()
        if self._last is not None:
            laps.append(now - self._last)
        self._last = now

    def on_train_epoch_start(self, *args: object) -> None:
        self._last = time.perf_counter()

    def on_train_batch_end(self, *args: object) -> None:
        self._lap(self.train)

    def on_validation_epoch_start(self, *args: object) -> None:
        self._last = time.perf_counter()

    def on_validation_batch_end(self, *args: object) -> None:
        self._lap(self.val)


def screen(name: str, overrides: list[str], steps: int, warmup: int) -> dict:
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose("train", overrides=[f"experiment={name}", "protocol=sim", *overrides])
    datamodule = instantiate(cfg.data)
    stage, stage_cfg = next(iter(cfg.stages.items()))
    pl.seed_everything(0)
    module = instantiate(stage_cfg.module)
    timer = BatchTimer()
    trainer = pl.Trainer(
        accelerator="cpu",
        max_steps=warmup + steps,
        limit_val_batches=warmup + steps,
        num_sanity_val_steps=0,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        callbacks=[timer],
    )
    trainer.fit(module, datamodule=datamodule)
    trainer.validate(module, datamodule=datamodule, verbose=False)
    datamodule.setup("test")
    row = {
        "system": name,
        "stages": list(cfg.stages),
        "first_stage": stage,
        "train_step_s": statistics.median(timer.train[warmup:]),
        "eval_batch_s": statistics.median(timer.val[warmup:]),
        "train_batches": len(datamodule.train_dataloader()),
        "val_batches": len(datamodule.val_dataloader()),
        "test_batches": len(datamodule.test_dataloader()),
    }
    print(row, flush=True)
    return row


def startup_seconds(row: dict, overrides: list[str], steps: int) -> dict:
    """Per-run cost the screen does not see (process start, data index, loggers, checkpoints):
    the wall time of a real protocol run of `row`'s system minus the screen's estimate of it."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "mulvprl.apps.train", f"experiment={row['system']}"]
        command += ["protocol=sim", f"trainer.max_steps={steps}", f"hydra.run.dir={out}/run"]
        command += ["report=false", "~callbacks.progress_bar", *overrides]
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        wall = time.perf_counter() - start
    # The run has no prediction pass: take one test pass off the estimate.
    compute = job_seconds(row, steps, 0.0) - row["test_batches"] * row["eval_batch_s"]
    return {"system": row["system"], "steps": steps, "wall_s": wall, "overhead_s": wall - compute}


def largest_budget(rows: list[dict], overhead_s: float, hours: float) -> tuple[int, float]:
    """The largest multiple of 10 steps whose protocol estimate (3 seeds, Table 6 systems × 3
    seeds) stays within `hours`, and that estimate in seconds."""
    steps = 10
    while protocol_seconds(rows, steps + 10, 3, MIRROR_SYSTEMS, 3, overhead_s) <= hours * 3600:
        steps += 10
    return steps, protocol_seconds(rows, steps, 3, MIRROR_SYSTEMS, 3, overhead_s)


def cpu_model() -> str:
    try:
        lines = subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()
        return next(line.split(":", 1)[1].strip() for line in lines if "Model name" in line)
    except (OSError, StopIteration):
        return platform.processor()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--systems", nargs="+", default=SYSTEMS)
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--warmup", type=int, default=2)
    parser.add_argument(
        "--calibrate", default="dronet_sl", help="system of the start-up measurement ('' for none)"
    )
    parser.add_argument("--calibrate-steps", type=int, default=30)
    parser.add_argument(
        "--hours", type=float, default=2.7, help="time the chosen budget's estimate may take"
    )
    parser.add_argument("overrides", nargs="*", help="extra mulvprl-train overrides")
    args = parser.parse_args()
    keep_freed_memory()  # as mulvprl-train does (keep_freed_memory: true)
    start = time.perf_counter()
    rows = [screen(s, args.overrides, args.steps, args.warmup) for s in args.systems]
    calibration = [
        startup_seconds(r, args.overrides, args.calibrate_steps)
        for r in rows
        if r["system"] == args.calibrate
    ]
    result = {
        "command": " ".join(["python bench/bench_protocol.py", *sys.argv[1:]]),
        "cpu": cpu_model(),
        "threads": torch.get_num_threads(),
        "steps": args.steps,
        "warmup": args.warmup,
        "wall_s": time.perf_counter() - start,
        "rows": rows,
    }
    if calibration:
        print(calibration[0], flush=True)
        result |= {"calibration": calibration[0], "overhead_s": calibration[0]["overhead_s"]}
    OUT.parent.mkdir(exist_ok=True)
    if args.systems != SYSTEMS and OUT.is_file():  # a rerun of some systems replaces their rows
        previous = json.loads(OUT.read_text())
        rows = [r for r in previous["rows"] if r["system"] not in args.systems] + rows
        kept = {k: previous[k] for k in ("calibration", "overhead_s") if k in previous}
        result = kept | result | {"rows": sorted(rows, key=lambda r: r["system"])}
        result["rerun"] = args.systems
    steps, seconds = largest_budget(result["rows"], result.get("overhead_s", 0.0), args.hours)
    result["budget"] = {"hours_allowed": args.hours, "steps": steps, "estimate_s": seconds}
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(f"budget: {steps} steps per stage, estimated {seconds:.0f} s = {seconds / 3600:.2f} h")
    print("| system | s/step | steps/s | s/eval batch | train/val/test batches |")
    print("|---|--:|--:|--:|--:|")
    for r in result["rows"]:
        print(
            f"| {r['system']} | {r['train_step_s']:.3f} | {1 / r['train_step_s']:.2f} | "
            f"{r['eval_batch_s']:.3f} | {r['train_batches']}/{r['val_batches']}/"
            f"{r['test_batches']} |"
        )


if __name__ == "__main__":
    main()
