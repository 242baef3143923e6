"""Streaming inference vs re-encoding the window, MulVPRL at 324×244 on one CPU thread, and
S = 8 streams stepped in one batched call against 8 streams stepped one by one.

    OMP_NUM_THREADS=1 .venv/bin/python bench/bench_streaming.py

Random weights (speed and size do not depend on them). Writes bench/results/streaming.json and
prints a Markdown table: PyTorch frames/s both ways, and with onnxruntime installed the fp32 ONNX
size against the 8 MB AI-deck budget and ONNX Runtime frames/s of the streaming graphs, fp32 and
with the encoder quantised to int8 (static, calibrated on the benchmark's frames; the GRU window
graph stays float).
"""

from __future__ import annotations

import json
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np
import torch

from mulvprl.control import StreamingPolicy
from mulvprl.export import (
    BUDGET_BYTES,
    PolicyGraph,
    Runner,
    export_graph,
    frames_per_second,
    onnxruntime_available,
    quantize_int8,
    streaming_graphs,
    torch_outputs,
)
from mulvprl.lightning_modules import SupervisedStage
from mulvprl.losses import BetaSchedule
from mulvprl.models import GRUTemporal, KerasLinear, MulVPRLEncoder, ProspectiveBackbone, TaskHeads

SIZE = (244, 324)
STREAMS = 8
OUT = Path(__file__).parent / "results" / "streaming.json"


def mulvprl() -> SupervisedStage:
    backbone = ProspectiveBackbone(
        MulVPRLEncoder(SIZE),
        GRUTemporal(128, 256),
        {"steer": KerasLinear(256, 128), "coll": KerasLinear(256, 128)},
    )
    return SupervisedStage(
        backbone, TaskHeads(128), partial(torch.optim.Adam), BetaSchedule(1.0, 0)
    ).eval()


def policy_fps(policy: StreamingPolicy, frames: np.ndarray, seconds: float = 3.0) -> float:
    policy.reset()
    policy(frames[0])
    count, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        policy(frames[count % len(frames)])
        count += 1
    return count / elapsed


def streams_fps(policy: StreamingPolicy, frames: np.ndarray, seconds: float = 3.0) -> float:
    """Frames/s summed over the streams of a batched policy, each step feeding every stream."""
    policy.reset()
    batch = [frames[i % len(frames)] for i in range(policy.streams)]
    policy.step(batch)
    count, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        policy.step(batch)
        count += policy.streams
    return count / elapsed


def main() -> None:
    torch.set_num_threads(1)
    torch.manual_seed(0)
    module = mulvprl()
    frames = np.random.default_rng(0).integers(0, 256, (16, *SIZE), dtype=np.uint8)
    streaming = StreamingPolicy(module, SIZE, history=3, step=2)
    window = StreamingPolicy(module, SIZE, history=3, step=2, streaming=False)
    result = {
        "input": list(SIZE),
        "threads": 1,
        "torch_streaming_fps": policy_fps(streaming, frames),
        "torch_reencode_fps": policy_fps(window, frames),
        # one stream at a time is torch_streaming_fps; batched, frames/s over all 8 streams
        f"torch_streaming_fps_{STREAMS}_streams_batched": streams_fps(
            StreamingPolicy(module, SIZE, history=3, step=2, streams=STREAMS), frames
        ),
    }
    if onnxruntime_available():
        with tempfile.TemporaryDirectory() as tmp:
            x = torch.rand(1, 4, 1, *SIZE)
            policy = export_graph(
                PolicyGraph(module),
                x,
                Path(tmp) / "p.onnx",
                "onnx",
                "frames",
                ["steer", "coll_prob"],
            )
            encoder, head = streaming_graphs(module, x)
            enc = export_graph(encoder, x[0, :1], Path(tmp) / "e.onnx", "onnx", "frame", ["e"])
            emb = torch.from_numpy(
                np.repeat(torch_outputs(encoder, x[0, :1].numpy())[0][None], 4, 1)
            )
            win = export_graph(
                head, emb, Path(tmp) / "w.onnx", "onnx", "embeddings", ["steer", "coll_prob"]
            )
            enc_fps = frames_per_second(Runner(enc), x[0, :1].numpy(), 3.0)
            win_fps = frames_per_second(Runner(win), emb.numpy(), 1.0)
            calibration = [f[None, None].astype(np.float32) / 255 for f in frames]
            enc8 = quantize_int8(enc, Path(tmp) / "e8.onnx", calibration)
            enc8_fps = frames_per_second(Runner(enc8), x[0, :1].numpy(), 3.0)
            result |= {
                "onnx_policy_bytes": policy.stat().st_size,
                "onnx_budget_bytes": BUDGET_BYTES,
                "onnx_reencode_fps": frames_per_second(Runner(policy), x.numpy(), 3.0),
                "onnx_streaming_fps": 1.0 / (1.0 / enc_fps + 1.0 / win_fps),
                "onnx_int8_encoder_bytes": enc8.stat().st_size,
                "onnx_fp32_encoder_bytes": enc.stat().st_size,
                "onnx_int8_streaming_fps": 1.0 / (1.0 / enc8_fps + 1.0 / win_fps),
            }
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print("| what | value |\n|---|---|")
    for key, value in result.items():
        print(f"| {key} | {value:.1f} |" if isinstance(value, float) else f"| {key} | {value} |")


if __name__ == "__main__":
    main()
