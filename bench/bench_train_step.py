"""MulVPRL stage-I training step at 324×244, batch 48 (240 frames forward and backward): a plain
eager fp32 NCHW reference against the project's defaults (channels-last; bf16 autocast where the
hardware has it natively, `mulvprl.precision`; freed memory kept for reuse, `mulvprl.allocator`)
and the options on top (fused Adam, torch.compile), with the GFLOP/s achieved against a large
matmul's in the same run.

    .venv/bin/python bench/bench_train_step.py [--compile]          # the CPU
    .venv/bin/python bench/bench_train_step.py --profile            # where the default's time goes
    python bench/bench_train_step.py --device cuda --batch 48 256 --compile   # a GPU (bench/gpu.sh)

Writes bench/results/train_step.json (train_step_cuda.json on a GPU); on a GPU also the peak
GPU memory of each configuration.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch

from mulvprl.allocator import keep_freed_memory
from mulvprl.losses import supcon_loss, supcr_loss
from mulvprl.models import GRUTemporal, KerasLinear, MulVPRLEncoder, ProspectiveBackbone

RESULTS = Path(__file__).resolve().parent / "results"
GFLOP_PER_FRAME_324x244 = 0.46  # forward + backward of the encoder (issue 8)
KEPT = "heap kept: "


def backbone(size: tuple[int, int], channels_last: bool) -> ProspectiveBackbone:
    torch.manual_seed(0)
    net = ProspectiveBackbone(
        MulVPRLEncoder(size),
        GRUTemporal(),
        {"steer": KerasLinear(256, 128), "coll": KerasLinear(256, 128)},
    )
    if not channels_last:  # the reference: undo the default memory format
        net = net.to(memory_format=torch.contiguous_format)
        trunk = net.encoder.trunk
        trunk.forward = lambda x, t=trunk: t.blocks(t.pool(t.stem(x)))
    return net


def random_batch(b: int, size: tuple[int, int]) -> tuple[torch.Tensor, ...]:
    """Observed frames, future frame, labels and task flags (a third collision samples)."""
    g = torch.Generator().manual_seed(0)
    return (
        torch.rand(b, 4, 1, *size, generator=g),
        torch.rand(b, 1, *size, generator=g),
        torch.rand(b, generator=g),
        (torch.arange(b) % 3 == 0).long(),
    )


def sync(device: str) -> None:
    if device == "cuda":
        torch.cuda.synchronize()


def step_time(
    net: torch.nn.Module,
    batch: tuple[torch.Tensor, ...],
    device: str,
    autocast: bool,
    compiled: bool,
    fused: bool,
    repeats: int,
) -> tuple[float, float | None]:
    """Best seconds per step over `repeats` after warm-up, and the peak GPU memory in MiB."""
    net = net.to(device)
    optimizer = torch.optim.Adam(net.parameters(), lr=1e-3, fused=fused or None)
    frames, future, labels, task = (x.to(device) for x in batch)
    forward = torch.compile(net.forward_with_future) if compiled else net.forward_with_future

    def step() -> None:
        with torch.autocast(device, dtype=torch.bfloat16, enabled=autocast):
            projections, fut = forward(frames, future)
        steer = task == 0
        p_s, p_c = projections["steer"], projections["coll"]
        loss = supcr_loss(p_s[steer], fut[steer], labels[steer], 0.25, len(task))
        loss = loss + supcon_loss(p_c[~steer], fut[~steer], labels[~steer], 0.25, len(task))
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    for _ in range(3 if compiled else 1):  # warm-up (and compilation)
        step()
    if device == "cuda":
        torch.cuda.reset_peak_memory_stats()
    times = []
    for _ in range(repeats):
        sync(device)
        start = time.perf_counter()
        step()
        sync(device)
        times.append(time.perf_counter() - start)
    memory = torch.cuda.max_memory_allocated() / 2**20 if device == "cuda" else None
    return min(times), memory


def profile_default(
    size: tuple[int, int], batch: tuple[torch.Tensor, ...], device: str, autocast: bool
) -> str:
    """The default step (or with bf16 autocast) under torch.profiler: the ops that take the time."""
    from torch.profiler import ProfilerActivity, profile

    keep_freed_memory()
    net = backbone(size, channels_last=True)
    step_time(net, batch, device, autocast, False, False, repeats=1)  # warm-up
    activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if device == "cuda" else [])
    with profile(activities=activities) as prof:
        step_time(net, batch, device, autocast, False, False, repeats=1)
    sort = "self_cuda_time_total" if device == "cuda" else "self_cpu_time_total"
    return prof.key_averages().table(sort_by=sort, row_limit=15)


def matmul_gflops(device: str, dtype: torch.dtype, n: int = 4096) -> float:
    a = torch.randn(n, n, device=device, dtype=dtype)
    b = torch.randn(n, n, device=device, dtype=dtype)
    a @ b
    sync(device)
    start = time.perf_counter()
    for _ in range(3):
        a @ b
    sync(device)
    return 3 * 2 * n**3 / (time.perf_counter() - start) / 1e9


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", type=int, nargs=2, default=(244, 324), metavar=("H", "W"))
    parser.add_argument("--batch", type=int, nargs="+", default=[48])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--device", default="cpu", choices=["cpu", "cuda"])
    parser.add_argument("--compile", action="store_true", help="also time torch.compile")
    parser.add_argument("--profile", action="store_true", help="only profile the default")
    parser.add_argument("--bf16", action="store_true", help="profile with bf16 autocast")
    args = parser.parse_args()
    size, device = tuple(args.size), args.device
    if args.profile:
        table = profile_default(size, random_batch(args.batch[0], size), device, args.bf16)
        RESULTS.mkdir(exist_ok=True)
        name = f"train_step_profile_{device}{'_bf16' if args.bf16 else ''}.txt"
        (RESULTS / name).write_text(table + "\n")
        print(table)
        return
    # name, channels_last, autocast, compile, fused Adam; the heap is kept (as mulvprl-train's
    # keep_freed_memory does) from the first KEPT row on: glibc's malloc cannot be put back.
    configs = [
        ("eager fp32 NCHW (reference)", False, False, False, False),
        ("channels-last fp32", True, False, False, False),
        ("channels-last + bf16 autocast", True, True, False, False),
        (KEPT + "channels-last fp32 (default)", True, False, False, False),
        (KEPT + "channels-last + bf16 autocast (mixed_precision=true)", True, True, False, False),
        (KEPT + "channels-last + bf16 + fused Adam", True, True, False, True),
    ]
    if args.compile:
        configs.append((KEPT + "channels-last + bf16 + torch.compile", True, True, True, False))
    peak = {
        "fp32": matmul_gflops(device, torch.float32),
        "bf16": matmul_gflops(device, torch.bfloat16),
    }
    rows, kept = [], False
    for b in args.batch:
        batch = random_batch(b, size)
        gflop = GFLOP_PER_FRAME_324x244 * 5 * b * (size[0] * size[1]) / (244 * 324)
        for name, channels_last, autocast, compiled, fused in configs:
            if name.startswith(KEPT) and not kept:
                kept = keep_freed_memory()
            net = backbone(size, channels_last)
            seconds, memory = step_time(net, batch, device, autocast, compiled, fused, args.repeats)
            rows.append(
                {
                    "config": name,
                    "batch": b,
                    "seconds": seconds,
                    "sequences_per_s": b / seconds,
                    "gflops": gflop / seconds,
                    "peak_memory_mib": memory,
                }
            )
            print(rows[-1], flush=True)
    result = {
        "command": "python bench/bench_train_step.py "
        + " ".join(
            ["--device", device, "--batch", *map(str, args.batch)]
            + (["--compile"] if args.compile else [])
        ),
        "device": torch.cuda.get_device_name() if device == "cuda" else "cpu",
        "size": size,
        "threads": torch.get_num_threads(),
        "matmul_gflops": peak,
        "rows": rows,
    }
    RESULTS.mkdir(exist_ok=True)
    name = "train_step.json" if device == "cpu" else f"train_step_{device}.json"
    (RESULTS / name).write_text(json.dumps(result, indent=2) + "\n")
    print(f"matmul 4096²: {peak['fp32']:.0f} GFLOP/s fp32, {peak['bf16']:.0f} GFLOP/s bf16")
    print("| configuration | batch | s/step | sequences/s | GFLOP/s | of fp32 matmul | memory |")
    print("|---|--:|--:|--:|--:|--:|--:|")
    for r in rows:
        memory = f"{r['peak_memory_mib']:.0f} MiB" if r["peak_memory_mib"] else "–"
        print(
            f"| {r['config']} | {r['batch']} | {r['seconds']:.3f} | {r['sequences_per_s']:.1f} | "
            f"{r['gflops']:.0f} | {r['gflops'] / peak['fp32']:.0%} | {memory} |"
        )


if __name__ == "__main__":
    main()
