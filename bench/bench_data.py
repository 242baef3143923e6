"""The training data pipeline at 324×244: sequences/s the DataModule delivers from the frame cache
with 0, 1 and 2 dataloader workers (uint8 batches turned into float frames, as on the device),
against the sequences/s the MulVPRL training step consumes (bench/results/train_step.json), and
the one-off cost of building the frame cache from the JPEGs (the first epoch's extra time).

    .venv/bin/python bench/bench_data.py [--scale small]

Records the simulator dataset on first use (outputs/bench/sim-<scale>-324x244). Writes
bench/results/data.json.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

from mulvprl.allocator import keep_freed_memory
from mulvprl.datamodules import NavigationDataModule

RESULTS = Path(__file__).resolve().parent / "results"
BATCH = 48


def datamodule(data: Path, cache: Path, workers: int) -> NavigationDataModule:
    return NavigationDataModule(
        root=str(data),
        name="sim",
        width=324,
        height=244,
        batch_size=BATCH,
        num_workers=workers,
        cache_dir=str(cache),
        seed=0,
    )


def delivered(dm: NavigationDataModule, batches: int) -> float:
    """Sequences/s over `batches` training batches, after the loader's first batch."""
    loader = iter(dm.train_dataloader())
    dm.on_after_batch_transfer(next(loader), 0)  # workers started, first batch in
    start = time.perf_counter()
    for _ in range(batches):
        dm.on_after_batch_transfer(next(loader), 0)
    return batches * BATCH / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scale", default="small", choices=["small", "paper"])
    parser.add_argument("--batches", type=int, default=100)
    args = parser.parse_args()
    data = Path(f"outputs/bench/sim-{args.scale}-324x244")
    cache = Path(f"outputs/bench/cache-{args.scale}")
    if not data.is_dir():
        from mulvprl.sim import record_dataset

        record_dataset(data, scale=args.scale, seed=0, width=324, height=244, progress=False)
    keep_freed_memory()  # as mulvprl-train does
    shutil.rmtree(cache, ignore_errors=True)
    dm = datamodule(data, cache, 0)
    start = time.perf_counter()
    dm.prepare_data()  # decode, resize and store every frame of every split once
    build_s = time.perf_counter() - start
    frames = sum(f.stat().st_size for f in cache.rglob("*.npy")) // (324 * 244)
    rows = []
    for workers in (0, 1, 2):
        dm = datamodule(data, cache, workers)
        dm.setup("fit")
        rows.append({"workers": workers, "sequences_per_s": delivered(dm, args.batches)})
        print(rows[-1], flush=True)
    step = json.loads((RESULTS / "train_step.json").read_text())
    consumed = {r["config"]: r["sequences_per_s"] for r in step["rows"]}
    fastest = max(consumed.values())
    epoch_sequences = len(dm.train_dataloader()) * BATCH
    result = {
        "command": f"python bench/bench_data.py --scale {args.scale}",
        "frames_in_cache": frames,
        "cache_build_s": build_s,
        "cache_build_frames_per_s": frames / build_s,
        "training_sequences_per_epoch": epoch_sequences,
        "epoch_training_s_at_fastest_step": epoch_sequences / fastest,
        "fastest_step_sequences_per_s": fastest,
        "rows": rows,
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "data.json").write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"frame cache: {frames} frames in {build_s:.1f} s ({frames / build_s:.0f} frames/s); "
        f"a training epoch ({epoch_sequences} sequences) at {fastest:.1f} sequences/s takes "
        f"{epoch_sequences / fastest:.0f} s"
    )
    print("| workers | sequences/s delivered | × the fastest training step |\n|---|--:|--:|")
    for r in rows:
        ratio = r["sequences_per_s"] / fastest
        print(f"| {r['workers']} | {r['sequences_per_s']:.0f} | {ratio:.0f}× |")


if __name__ == "__main__":
    main()
