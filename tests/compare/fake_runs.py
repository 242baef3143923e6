"""Fake run directories that follow the training app's contract (config, overrides, stages,
metrics.json), written in milliseconds."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

CONFIG = """\
system: {system}
seed: {seed}
resume: true
data:
  name: {data}
  root: ${{paths.data_dir}}/{data}
  batch_size: 8
hp: ${{hparams.${{data.name}}}}
stages:
{stages}
"""
HYDRA = """\
hydra:
  job:
    name: train
    override_dirname: seed={seed}
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - experiment
        - data
        - resume
        - trainer.accelerator
"""
TWO_STAGES = ("contrastive", "head")
# The fingerprint of the test frames every fake run was scored on, unless a test says otherwise.
COMMON_FRAMES = "5f0c" * 10


def fake_metrics(system: str, data: str, seed: int, **values: float) -> dict[str, Any]:
    return {
        "system": system,
        "data": data,
        "seed": seed,
        "params/total": 1_983_234,
        "params/trainable": 258,
        "checkpoints": {"head": "head/best.ckpt"},
        "test/frames_hash": COMMON_FRAMES,
        **{f"test/{k}": v for k, v in values.items()},
    }


def write_run(
    run_dir: Path,
    system: str = "mulvprl",
    data: str = "sim",
    seed: int = 0,
    metrics: dict[str, Any] | str | None = None,
    stages: tuple[str, ...] = TWO_STAGES,
    done: tuple[str, ...] | None = None,
    started: tuple[str, ...] = (),
    overrides: tuple[str, ...] = (),
) -> Path:
    """A run folder as the training app leaves it: metrics is a dict, raw text, or None (no
    metrics.json); `done` stages have done.json, `started` ones only last.ckpt."""
    hydra_dir = run_dir / ".hydra"
    hydra_dir.mkdir(parents=True)
    stage_yaml = "\n".join(f"  {s}:\n    monitor: val/loss" for s in stages)
    config = CONFIG.format(system=system, seed=seed, data=data, stages=stage_yaml)
    (hydra_dir / "config.yaml").write_text(config)
    all_overrides = [f"experiment={system}", f"data={data}", f"seed={seed}", *overrides]
    (hydra_dir / "overrides.yaml").write_text("".join(f"- {o}\n" for o in all_overrides))
    (hydra_dir / "hydra.yaml").write_text(HYDRA.format(seed=seed))
    finished = metrics is not None
    for stage in stages if done is None and finished else (done or ()):
        (run_dir / stage).mkdir()
        (run_dir / stage / "last.ckpt").write_bytes(b"ckpt")
        (run_dir / stage / "done.json").write_text('{"best_checkpoint": "x"}')
    for stage in started:
        (run_dir / stage).mkdir()
        (run_dir / stage / "last.ckpt").write_bytes(b"ckpt")
    if isinstance(metrics, dict):
        (run_dir / "metrics.json").write_text(json.dumps(metrics))
    elif isinstance(metrics, str):
        (run_dir / "metrics.json").write_text(metrics)
    return run_dir
