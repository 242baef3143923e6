"""Peak host memory of training every system at its paper settings (data=hdin: 324×244, batch 48;
data=dronet: 200×200, batch 32), CPU, fp32, with the app's memory plan (mulvprl.memory: estimate,
activation checkpointing above `memory.budget_gb`).

    flock /work/heavy.lock .venv/bin/python bench/bench_memory_systems.py [--systems a,b] \
        [--data hdin,dronet] [--steps 2]

Each configuration runs in a fresh process, one after the other (on a shared machine, under
`flock /work/heavy.lock`: one heavy job at a time): the first stage of the system (the one that
trains the encoder) takes `--steps` optimiser steps on a synthetic batch of the real shape; the
peak is the process's VmHWM. A configuration whose estimate exceeds `--max-gb` is not run; its
estimate is reported instead. Writes bench/results/memory_systems.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

OUT = Path(__file__).parent / "results" / "memory_systems.json"
HEAVY = ("deepexplorer_sil", "aco_cl", "vivit_cl", "lstm3d_sl", "mulvprl")
GIB = 2**30


def peak_kib() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return 0


def guard(max_gb: float) -> None:
    """Exit at once if this process grows past `max_gb` (a wrong estimate must not take the
    shared machine down)."""

    def watch() -> None:
        while True:
            for line in Path("/proc/self/status").read_text().splitlines():
                if line.startswith("VmRSS:") and int(line.split()[1]) > max_gb * 2**20:
                    print(json.dumps({"error": f"stopped above {max_gb} GiB"}), flush=True)
                    os._exit(3)
            time.sleep(0.05)

    threading.Thread(target=watch, daemon=True).start()


def measure(system: str, data: str, steps: int, max_gb: float, overrides: list[str]) -> dict:
    """In this process: plan and take `steps` training steps of the system's first stage."""
    import torch
    from hydra import compose, initialize_config_module
    from hydra.utils import instantiate

    import mulvprl.apps  # noqa: F401  (registers the config resolvers)
    from mulvprl.allocator import keep_freed_memory, return_freed_memory
    from mulvprl.datamodules import data_preprocess
    from mulvprl.memory import MemoryBudgetError, estimate, plan_checkpointing, probe_batch

    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose("train", [f"experiment={system}", f"data={data}", "data.root=/x", *overrides])
    if cfg.keep_freed_memory:
        keep_freed_memory()
    torch.manual_seed(0)
    stage = next(iter(cfg.stages))
    module = instantiate(cfg.stages[stage].module)
    d = cfg.data
    size = data_preprocess(d).output_size
    frames = d.history + 1
    row = {"system": system, "data": data, "stage": stage, "batch": d.batch_size}
    row |= {"frames_per_batch": d.batch_size * (frames + int(d.future)), "image": list(size)}
    start = time.perf_counter()
    estimated = estimate(module, d.batch_size, frames, size, d.future)
    row["estimate_s"] = time.perf_counter() - start
    row["estimate_plain_gib"] = estimated.total() / GIB
    row["estimate_checkpointed_gib"] = (
        None if estimated.checkpointed is None else estimated.total(True) / GIB
    )
    what = f"experiment={system} data={data} stage {stage}"
    try:
        on = plan_checkpointing(
            module, estimated, cfg.memory.budget_gb, cfg.memory.checkpointing, what
        )
    except MemoryBudgetError as error:
        return row | {"error": str(error)}
    row["checkpointing"] = on
    if on and cfg.keep_freed_memory:
        return_freed_memory()  # as mulvprl-train does
    row["estimate_gib"] = estimated.total(on) / GIB
    if row["estimate_gib"] > max_gb:
        return row | {"skipped": f"estimate above {max_gb} GiB"}
    guard(max_gb)
    optimizer = module.configure_optimizers()["optimizer"]
    module.train()
    seconds = []
    for _ in range(steps):
        batch = probe_batch(d.batch_size, frames, *size, d.future)
        start = time.perf_counter()
        parts = module.training_loss(batch)
        optimizer.zero_grad()
        parts["loss"].backward()
        optimizer.step()
        seconds.append(time.perf_counter() - start)
        del batch, parts
    return row | {"steps": steps, "step_s": seconds, "peak_rss_gib": peak_kib() / GIB * 1024}


def run_one(system: str, data: str, args: argparse.Namespace) -> dict:
    command = [sys.executable, __file__, "--one", system, data, "--steps", str(args.steps)]
    command += ["--max-gb", str(args.max_gb), *(f"--set={o}" for o in args.set)]
    env = os.environ | {"OMP_NUM_THREADS": str(args.threads), "MKL_NUM_THREADS": str(args.threads)}
    out = subprocess.run(command, capture_output=True, text=True, env=env)
    lines = out.stdout.strip().splitlines()
    if out.returncode != 0 or not lines:
        tail = out.stderr.strip().splitlines()[-1:] or ["no output"]
        return {"system": system, "data": data, "error": f"exit {out.returncode}: {tail[0]}"}
    return {"system": system, "data": data} | json.loads(lines[-1])


def table(rows: list[dict]) -> str:
    lines = [
        "| system | data | frames/batch | checkpointing | estimate | peak RSS | s/step |",
        "|---|---|--:|---|--:|--:|--:|",
    ]
    for r in rows:
        if "error" in r and "estimate_plain_gib" not in r:
            lines.append(f"| {r['system']} | {r['data']} | | | | {r['error']} | |")
            continue
        est = r.get("estimate_gib", r["estimate_plain_gib"])
        peak = (
            f"{r['peak_rss_gib']:.1f} GiB"
            if "peak_rss_gib" in r
            else r.get("skipped", r.get("error"))
        )
        step = f"{r['step_s'][-1]:.0f}" if "step_s" in r else ""
        ckpt = "on" if r.get("checkpointing") else "off"
        lines.append(
            f"| {r['system']} | {r['data']} | {r['frames_per_batch']} | {ckpt} | {est:.1f} GiB | "
            f"{peak} | {step} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", default="all", help="comma-separated experiment names")
    parser.add_argument("--data", default="hdin,dronet")
    parser.add_argument("--steps", type=int, default=2)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--max-gb", type=float, default=14.0, help="do not run above this estimate")
    parser.add_argument("--set", action="append", default=[], help="extra Hydra override")
    parser.add_argument("--one", nargs=2, metavar=("SYSTEM", "DATA"), help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(*args.one, args.steps, args.max_gb, args.set)), flush=True)
        return
    from mulvprl.conf import __file__ as conf_init

    every = sorted(p.stem for p in (Path(conf_init).parent / "experiment").glob("*.yaml"))
    systems = every if args.systems == "all" else args.systems.split(",")
    rows = []
    for data in args.data.split(","):
        # dronet: the five systems whose memory depends most on the frame size
        for system in systems if data == "hdin" or args.systems != "all" else HEAVY:
            rows.append(run_one(system, data, args))
            print(json.dumps(rows[-1]), flush=True)
    args.out.parent.mkdir(exist_ok=True)
    command = "python bench/bench_memory_systems.py " + " ".join(sys.argv[1:])
    args.out.write_text(json.dumps({"command": command.strip(), "rows": rows}, indent=2) + "\n")
    print(table(rows))


if __name__ == "__main__":
    main()
