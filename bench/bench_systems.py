"""Parameters, parameter bytes and CPU inference speed of every system at 324×244 (the paper's
Table 6, for all 15 systems): frames/s of the streaming policy (one encoder pass per frame, the
window's embeddings kept in a ring buffer) and of re-encoding the whole window every frame, fp32
PyTorch on one thread.

    .venv/bin/python bench/bench_systems.py

Random weights (speed and size do not depend on them). Writes bench/results/systems.json.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import torch
from hydra import compose, initialize_config_module
from hydra.utils import instantiate

import mulvprl.apps  # noqa: F401  (registers the config resolvers)
from mulvprl.conf import __file__ as conf_init
from mulvprl.control import StreamingPolicy
from mulvprl.models import count_parameters

SIZE = (244, 324)
OUT = Path(__file__).parent / "results" / "systems.json"
SYSTEMS = sorted(p.stem for p in (Path(conf_init).parent / "experiment").glob("*.yaml"))


def policy_fps(policy: StreamingPolicy, frames: np.ndarray, seconds: float) -> float:
    policy.reset()
    for frame in frames[: policy.span]:  # fill the window
        policy(frame)
    count, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        policy(frames[count % len(frames)])
        count += 1
    return count / elapsed


def measure(name: str, frames: np.ndarray, seconds: float) -> dict:
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose("train", overrides=[f"experiment={name}", "data=hdin", "data.root=/x"])
    torch.manual_seed(0)
    module = instantiate(cfg.stages[list(cfg.stages)[-1]].module).eval()
    params = count_parameters(module)
    kwargs = {"history": cfg.data.history, "step": cfg.data.step}
    streaming = StreamingPolicy(module, SIZE, **kwargs)
    window = StreamingPolicy(module, SIZE, **kwargs, streaming=False)
    with torch.inference_mode():
        row = {
            "system": name,
            "frames": cfg.data.history + 1,
            "parameters": params,
            "fp32_bytes": 4 * params,
            "streams": streaming.streaming,
            "streaming_fps": policy_fps(streaming, frames, seconds),
            "reencode_fps": policy_fps(window, frames, seconds),
        }
    print(row, flush=True)
    return row


def main() -> None:
    torch.set_num_threads(1)
    frames = np.random.default_rng(0).integers(0, 256, (16, *SIZE), dtype=np.uint8)
    rows = [measure(name, frames, seconds=2.0) for name in SYSTEMS]
    OUT.parent.mkdir(exist_ok=True)
    result = {"command": "python bench/bench_systems.py", "input": list(SIZE), "threads": 1}
    OUT.write_text(json.dumps(result | {"rows": rows}, indent=2) + "\n")
    print("| system | frames | parameters | fp32 bytes | streaming fps | re-encode fps |")
    print("|---|--:|--:|--:|--:|--:|")
    for r in rows:
        stream = f"{r['streaming_fps']:.1f}" if r["streams"] else "(re-encodes)"
        print(
            f"| {r['system']} | {r['frames']} | {r['parameters']:,} | "
            f"{r['fp32_bytes'] / 2**20:.1f} MiB | {stream} | {r['reencode_fps']:.1f} |"
        )


if __name__ == "__main__":
    main()
