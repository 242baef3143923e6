"""Export round trips: the deployable graphs match PyTorch, on tiny models and a trained one."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

sys.path.insert(0, str(Path(__file__).parents[1] / "control"))  # tiny systems, train_tiny

from tiny_systems import SIZE, conv3d_lstm_net, mulvprl_stage
from trained import train_tiny

from mulvprl.errors import MulvprlError
from mulvprl.export import (
    PolicyGraph,
    Runner,
    export_graph,
    max_abs_difference,
    onnxruntime_available,
    output_names,
    quantize_int8,
    streaming_graphs,
    torch_outputs,
)


@pytest.fixture(scope="module")
def tiny_ckpt(tiny_sim_root: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return train_tiny(tiny_sim_root, tmp_path_factory.mktemp("trained"))


needs_ort = pytest.mark.skipif(
    not onnxruntime_available(), reason="onnx/onnxruntime not installed (pip install '.[export]')"
)


def windows(n: int, t: int = 4) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    return [rng.random((1, t, 1, *SIZE), dtype=np.float32) for _ in range(n)]


@pytest.mark.parametrize("fmt", ["torchscript", pytest.param("onnx", marks=needs_ort)])
def test_policy_and_streaming_graphs_match_pytorch(fmt: str, tmp_path: Path) -> None:
    module = mulvprl_stage()
    checks = windows(3)
    example = torch.from_numpy(checks[0])
    assert output_names(module, example) == ["steer", "coll_prob"]
    graph = PolicyGraph(module)
    path = export_graph(
        graph, example, tmp_path / f"policy.{fmt}", fmt, "frames", ["steer", "coll_prob"]
    )
    runner = Runner(path)
    assert max_abs_difference(graph, runner, checks) < 1e-4
    steer, coll = runner(checks[1])
    assert steer.shape == (1,) and 0.0 < float(coll[0]) < 1.0
    assert float(steer[0]) == pytest.approx(
        float(module(torch.from_numpy(checks[1]))["steer"][0]), abs=1e-4
    )

    encoder, window = streaming_graphs(module, example)
    frame = checks[0][0, :1]
    enc = Runner(
        export_graph(
            encoder, torch.from_numpy(frame), tmp_path / f"e.{fmt}", fmt, "frame", ["embedding"]
        )
    )
    assert max_abs_difference(encoder, enc, [frame]) < 1e-4
    embeddings = torch_outputs(encoder, checks[0][0])[0][None]
    win = Runner(
        export_graph(
            window,
            torch.from_numpy(embeddings),
            tmp_path / f"w.{fmt}",
            fmt,
            "embeddings",
            ["steer", "coll_prob"],
        )
    )
    # encoder per frame + window graph == the whole policy on the same window
    assert np.allclose(win(embeddings)[0], runner(checks[0])[0], atol=1e-4)


def test_systems_without_a_frame_encoder_export_only_the_whole_policy() -> None:
    with pytest.raises(MulvprlError, match="no per-frame encoder"):
        streaming_graphs(conv3d_lstm_net(), torch.from_numpy(windows(1)[0]))


@needs_ort
def test_int8_model_is_smaller_and_close(tmp_path: Path) -> None:
    module = mulvprl_stage()
    graph = PolicyGraph(module)
    checks = windows(4)
    fp32 = export_graph(
        graph,
        torch.from_numpy(checks[0]),
        tmp_path / "p.onnx",
        "onnx",
        "frames",
        ["steer", "coll_prob"],
    )
    int8 = quantize_int8(fp32, tmp_path / "p.int8.onnx", windows(8))
    assert int8.stat().st_size < 0.6 * fp32.stat().st_size
    assert max_abs_difference(graph, Runner(int8), checks) < 0.1


@needs_ort
def test_export_app_on_a_trained_checkpoint(tiny_ckpt: Path, tmp_path: Path) -> None:
    from omegaconf import OmegaConf

    from mulvprl.apps.export import export_checkpoint, summary_lines

    cfg = OmegaConf.load(Path(__file__).parents[2] / "conf" / "export.yaml")
    cfg.ckpt, cfg.out, cfg.quantize, cfg.fps_seconds = str(tiny_ckpt), str(tmp_path), "int8", 0.05
    cfg.check_windows, cfg.calibration_windows = 4, 4
    report = export_checkpoint(cfg)
    assert json.loads((tmp_path / "export.json").read_text()) == report
    assert report["policy"]["max_abs_diff"] < 1e-4
    assert report["streaming"]["encoder"]["max_abs_diff"] < 1e-4
    assert report["policy"]["bytes"] < report["budget_bytes"]
    assert report["int8"]["bytes"] < report["policy"]["bytes"]
    change = report["test_metrics"]["int8_change"]
    assert set(change) >= {"steer_rmse", "steer_eva"}
    assert all(np.isfinite(v) for v in change.values())
    assert any("int8 test change" in line for line in summary_lines(report))
    with pytest.raises(MulvprlError, match="needs format=onnx"):
        cfg.format = "torchscript"
        export_checkpoint(cfg)
