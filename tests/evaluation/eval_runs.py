"""Tiny trained runs and composed configs for the eval tests (imported by conftest.py and tests)."""

from __future__ import annotations

from pathlib import Path

from shared import TINY_SIZE, compose_app


def train_tiny(tiny_sim_root: Path, tmp: Path, *overrides: str) -> dict:
    """Train a smoke run whose test step sees every test sample; its metrics, dir, checkpoint."""
    from mulvprl.training import train_stages as train

    cfg = compose_app(
        "train",
        f"paths.output_dir={tmp / 'outputs'}",
        f"data.root={tiny_sim_root}",
        f"data.width={TINY_SIZE[0]}",
        f"data.height={TINY_SIZE[1]}",
        "data.simulate=null",
        "data.batch_size=4",
        "logger=csv",
        "trainer.accelerator=cpu",
        "~callbacks.progress_bar",
        "debug=smoke",
        "trainer.limit_test_batches=null",
        *overrides,
    )
    run_dir = tmp / "run"
    metrics = train(cfg, run_dir)
    last_stage = list(cfg.stages)[-1]
    return {"metrics": metrics, "run_dir": run_dir, "ckpt": metrics["checkpoints"][last_stage]}
