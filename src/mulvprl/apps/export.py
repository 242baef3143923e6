"""mulvprl-export: write the deployable graphs of a checkpoint and measure what deployment needs.

Files: `policy.<ext>` (observed frames → steering, collision probability) and, for systems with a
per-frame encoder, `encoder.<ext>` + `window.<ext>` for streaming. Reported in `export.json`: the
maximum |exported − PyTorch| on real test windows, bytes against the 8 MB AI-deck budget,
frames/s on `threads` CPU threads, and with quantize=int8 the test-metric change.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig

from mulvprl.apps.cli import check_writable, hydra_app
from mulvprl.apps.user_errors import exit_on_user_error
from mulvprl.checkpoints import load_trained
from mulvprl.errors import MulvprlError
from mulvprl.export import (
    BUDGET_BYTES,
    PolicyGraph,
    Runner,
    export_graph,
    frames_per_second,
    max_abs_difference,
    output_names,
    quantize_int8,
    streaming_graphs,
    torch_outputs,
)
from mulvprl.metrics import NavigationMetrics
from mulvprl.run_dir import write_json_atomic
from mulvprl.tasks import COLL_KEY, STEER_KEY

SUFFIX = {"onnx": ".onnx", "torchscript": ".pt"}


@contextmanager
def _quiet_root_logger() -> Iterator[None]:
    """ONNX Runtime's quantiser warns on the root logger for every 1-D weight."""
    root = logging.getLogger()
    level = root.level
    root.setLevel(logging.ERROR)
    try:
        yield
    finally:
        root.setLevel(level)


def split_batches(config: DictConfig, split: str) -> Iterator[dict[str, torch.Tensor]]:
    """Float batches of the common test frames of one split of the run's own dataset (the frames
    the model was tested on)."""
    datamodule = instantiate(config.data, num_workers=0)
    if not Path(datamodule.root).is_dir():
        raise MulvprlError(f"data.root={datamodule.root}: the run's dataset is not on this machine")
    return datamodule.float_batches(split)


def windows(config: DictConfig, split: str, n: int) -> list[np.ndarray]:
    """Up to n single windows (1, T, 1, H, W) spread over the split."""
    frames = torch.cat([b["frames"] for b in split_batches(config, split)])
    pick = np.linspace(0, len(frames) - 1, min(n, len(frames))).round().astype(int)
    return [frames[i : i + 1].numpy() for i in pick]


def exported_metrics(runner: Runner, config: DictConfig, tasks: tuple[str, ...]) -> dict:
    """The paper's test metrics of an exported policy graph, one window at a time."""
    # The trivial references (constant prediction, majority class) need the training split.
    metrics = NavigationMetrics(tasks, references=False)
    for batch in split_batches(config, "testing"):
        outs = np.stack([np.concatenate(runner(w[None].numpy())) for w in batch["frames"]])
        outputs = {STEER_KEY: torch.from_numpy(outs[:, 0])}
        if COLL_KEY in tasks:
            outputs[COLL_KEY] = torch.logit(torch.from_numpy(outs[:, 1]).double(), eps=1e-7).float()
        metrics.update(outputs, batch)
    return {k: float(v) for k, v in metrics.compute().items()}


def export_checkpoint(cfg: DictConfig) -> dict[str, Any]:
    """Export, check and measure; returns (and writes) the report."""
    torch.set_num_threads(int(cfg.threads))
    if cfg.quantize not in (None, "int8"):
        raise MulvprlError(f"quantize={cfg.quantize}: expected null or int8")
    if cfg.quantize and cfg.format != "onnx":
        raise MulvprlError("quantize=int8: needs format=onnx (ONNX Runtime quantisation)")
    ckpt = Path(cfg.ckpt)
    if cfg.out:
        check_writable(cfg.out, "out")
    trained = load_trained(ckpt)
    module, config = trained.module, trained.config
    out = Path(cfg.out) if cfg.out else ckpt.parent / f"{ckpt.stem}-export"
    check_writable(out, "out")
    suffix = SUFFIX.get(cfg.format, "")
    checks = windows(config, "testing", int(cfg.check_windows))
    example = torch.from_numpy(checks[0])
    names = output_names(module, example)

    graph = PolicyGraph(module).eval()
    policy_path = export_graph(graph, example, out / f"policy{suffix}", cfg.format, "frames", names)
    policy = Runner(policy_path, int(cfg.threads))
    report: dict[str, Any] = {
        "ckpt": str(ckpt),
        "system": str(config.get("system")),
        "format": cfg.format,
        "input": list(example.shape),
        "outputs": names,
        "budget_bytes": BUDGET_BYTES,
        "policy": {
            "path": str(policy_path),
            "bytes": policy_path.stat().st_size,
            "max_abs_diff": max_abs_difference(graph, policy, checks),
            "windows_per_s": frames_per_second(policy, checks[0], float(cfg.fps_seconds)),
        },
    }
    try:
        encoder, window = streaming_graphs(module, example)
    except MulvprlError:
        encoder = window = None
    if encoder is not None:
        frames = [w[0, -1:] for w in checks]
        embeddings = [torch_outputs(encoder, w[0])[0][None] for w in checks]
        enc_path = export_graph(
            encoder,
            torch.from_numpy(frames[0]),
            out / f"encoder{suffix}",
            cfg.format,
            "frame",
            ["embedding"],
        )
        win_path = export_graph(
            window,
            torch.from_numpy(embeddings[0]),
            out / f"window{suffix}",
            cfg.format,
            "embeddings",
            names,
        )
        enc_run, win_run = Runner(enc_path, int(cfg.threads)), Runner(win_path, int(cfg.threads))
        enc_fps = frames_per_second(enc_run, frames[0], float(cfg.fps_seconds))
        win_fps = frames_per_second(win_run, embeddings[0], float(cfg.fps_seconds))
        report["streaming"] = {
            "encoder": {
                "path": str(enc_path),
                "bytes": enc_path.stat().st_size,
                "max_abs_diff": max_abs_difference(encoder, enc_run, frames),
            },
            "window": {
                "path": str(win_path),
                "bytes": win_path.stat().st_size,
                "max_abs_diff": max_abs_difference(window, win_run, embeddings),
            },
            # one frame = one encoder pass + the temporal model and heads on the window
            "frames_per_s": 1.0 / (1.0 / enc_fps + 1.0 / win_fps),
        }
    tasks = (STEER_KEY, COLL_KEY) if "coll_prob" in names else (STEER_KEY,)
    if cfg.metrics:
        report["test_metrics"] = {"exported": exported_metrics(policy, config, tasks)}
    if cfg.quantize == "int8":
        calibration = windows(config, "validation", int(cfg.calibration_windows))
        with _quiet_root_logger():
            int8_path = quantize_int8(policy_path, out / "policy.int8.onnx", calibration)
        int8 = Runner(int8_path, int(cfg.threads))
        report["int8"] = {
            "path": str(int8_path),
            "bytes": int8_path.stat().st_size,
            "max_abs_diff": max_abs_difference(graph, int8, checks),
            "windows_per_s": frames_per_second(int8, checks[0], float(cfg.fps_seconds)),
        }
        if cfg.metrics:
            fp32 = report["test_metrics"]["exported"]
            q = exported_metrics(int8, config, tasks)
            report["test_metrics"]["int8"] = q
            report["test_metrics"]["int8_change"] = {k: q[k] - fp32[k] for k in fp32 if k in q}
    write_json_atomic(out / "export.json", report)
    return report


def summary_lines(report: dict[str, Any]) -> list[str]:
    """A few lines for the terminal; export.json has everything."""
    mb = 1024 * 1024
    p = report["policy"]
    lines = [
        f"{report['system']} -> {p['path']} ({report['format']}, input {report['input']})",
        f"  policy: {p['bytes'] / mb:.2f} MB of {report['budget_bytes'] / mb:.0f} MB, "
        f"max |diff| vs PyTorch {p['max_abs_diff']:.2e}, {p['windows_per_s']:.0f} windows/s",
    ]
    if "streaming" in report:
        s = report["streaming"]
        lines.append(
            f"  streaming: encoder {s['encoder']['max_abs_diff']:.2e}, window "
            f"{s['window']['max_abs_diff']:.2e} max |diff|, {s['frames_per_s']:.0f} frames/s"
        )
    if "int8" in report:
        q = report["int8"]
        lines.append(
            f"  int8: {q['bytes'] / mb:.2f} MB, max |diff| {q['max_abs_diff']:.2e}, "
            f"{q['windows_per_s']:.0f} windows/s"
        )
    change = report.get("test_metrics", {}).get("int8_change")
    if change:
        keys = [k for k in ("steer_rmse", "steer_eva", "coll_acc", "coll_f1") if k in change]
        lines.append("  int8 test change: " + ", ".join(f"{k} {change[k]:+.4f}" for k in keys))
    return lines


@hydra_app("export")
def main(cfg: DictConfig) -> None:
    with exit_on_user_error():
        report = export_checkpoint(cfg)
    print("\n".join(summary_lines(report)))


if __name__ == "__main__":
    main()
