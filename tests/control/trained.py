"""A tiny trained MulVPRL checkpoint (debug=smoke on the tiny simulator data) for app tests."""

from __future__ import annotations

from pathlib import Path

from shared import TINY_SIZE, compose_config

from mulvprl import training


def train_tiny(tiny_sim_root: Path, out: Path, *overrides: str) -> Path:
    """Train both stages for two batches each; returns the head stage's best checkpoint."""
    cfg = compose_config(
        f"paths.output_dir={out / 'outputs'}",
        f"data.root={tiny_sim_root}",
        f"data.width={TINY_SIZE[0]}",
        f"data.height={TINY_SIZE[1]}",
        "data.simulate=null",
        "data.batch_size=8",
        "logger=csv",
        "trainer.accelerator=cpu",
        "~callbacks.progress_bar",
        "debug=smoke",
        *overrides,
    )
    metrics = training.train_stages(cfg, out / "run")
    return Path(metrics["checkpoints"]["head"])
