"""Stage II epoch time: the frozen MulVPRL backbone re-run on every batch against the cached
frozen features (`SupervisedStage(cache_features=True)`, the default: computed once when training
starts, reused after). Real Lightning fits at 324×244, batch 48, with bf16 autocast where native
(what `mixed_precision=true` gives).

    .venv/bin/python bench/bench_stage2.py [--epochs 2]

Each configuration runs in a fresh process (a fit leaves the heap in a state that slowed the
next fit's first pass by half). Whole epochs (every training sample once): an epoch cut short by
`limit_train_batches` would see mostly samples the cache has not stored yet.

Uses the dataset of bench_data.py (outputs/bench/sim-small-324x244, recorded if absent). Writes
bench/results/stage2.json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import lightning.pytorch as pl
import torch

from mulvprl.allocator import keep_freed_memory
from mulvprl.datamodules import NavigationDataModule
from mulvprl.lightning_modules import SupervisedStage
from mulvprl.losses import BetaSchedule
from mulvprl.models import GRUTemporal, KerasLinear, MulVPRLEncoder, ProspectiveBackbone, TaskHeads
from mulvprl.precision import auto_precision

RESULTS = Path(__file__).resolve().parent / "results" / "stage2.json"
DATA = Path("outputs/bench/sim-small-324x244")
SIZE = (244, 324)


class EpochTimer(pl.Callback):
    """Epoch times, and the time from the start of training to the first epoch (where the module
    fills its feature cache: callbacks' `on_train_start` runs before the module's)."""

    def __init__(self) -> None:
        self.seconds: list[float] = []

    def on_train_start(self, trainer: pl.Trainer, module: pl.LightningModule) -> None:
        self.train_start = time.perf_counter()

    def on_train_epoch_start(self, trainer: pl.Trainer, module: pl.LightningModule) -> None:
        self.start = time.perf_counter()
        if not self.seconds:
            self.before_first_epoch = self.start - self.train_start

    def on_train_epoch_end(self, trainer: pl.Trainer, module: pl.LightningModule) -> None:
        self.seconds.append(time.perf_counter() - self.start)


def stage_two(cache_features: bool) -> SupervisedStage:
    torch.manual_seed(0)
    backbone = ProspectiveBackbone(
        MulVPRLEncoder(SIZE),
        GRUTemporal(128, 256),
        {"steer": KerasLinear(256, 128), "coll": KerasLinear(256, 128)},
    )
    return SupervisedStage(
        backbone,
        TaskHeads(128),
        partial(torch.optim.Adam, lr=1e-2),
        BetaSchedule(1.0, -1),
        cache_features=cache_features,
    )


def epoch_times(cache_features: bool, epochs: int) -> tuple[float, list[float]]:
    if not DATA.is_dir():
        from mulvprl.sim import record_dataset

        record_dataset(DATA, scale="small", seed=0, width=324, height=244, progress=False)
    dm = NavigationDataModule(
        root=str(DATA),
        name="sim",
        width=324,
        height=244,
        batch_size=48,
        future=False,
        cache_dir="outputs/bench/cache-small",
        seed=0,
    )
    timer = EpochTimer()
    trainer = pl.Trainer(
        accelerator="cpu",
        precision=auto_precision("cpu", mixed=True),
        max_epochs=epochs,
        limit_val_batches=0,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        callbacks=[timer],
    )
    trainer.fit(stage_two(cache_features), datamodule=dm)
    return timer.before_first_epoch, timer.seconds


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--one", choices=["cached", "recomputed"], help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:  # one configuration, in this fresh process; prints its times as JSON
        keep_freed_memory()  # as mulvprl-train does
        print(json.dumps(epoch_times(args.one == "cached", args.epochs)))
        return
    rows, setup = {}, {}
    for name in ("recomputed", "cached"):
        command = [sys.executable, __file__, "--one", name, "--epochs", str(args.epochs)]
        out = subprocess.run(command, capture_output=True, text=True, check=True).stdout
        setup[name], rows[name] = json.loads(out.strip().splitlines()[-1])
        print(name, f"{setup[name]:.2f}", [f"{s:.2f}" for s in rows[name]], flush=True)
    later = {k: min(v[1:]) for k, v in rows.items()}
    result = {
        "command": f"python bench/bench_stage2.py --epochs {args.epochs}",
        "precision": auto_precision("cpu", mixed=True),
        "threads": torch.get_num_threads(),
        "before_first_epoch_seconds": setup,
        "epoch_seconds": rows,
        "later_epoch_speedup": later["recomputed"] / later["cached"],
    }
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    print("| features | before epoch 1 | first epoch | later epochs (best) |\n|---|--:|--:|--:|")
    for name, seconds in rows.items():
        print(f"| {name} | {setup[name]:.2f} s | {seconds[0]:.2f} s | {later[name]:.2f} s |")
    print(f"later-epoch speed-up: {result['later_epoch_speedup']:.1f}×")


if __name__ == "__main__":
    main()
