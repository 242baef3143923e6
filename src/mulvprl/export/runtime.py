"""ONNX and TorchScript files of the deployable graphs, and how they compare with PyTorch."""

from __future__ import annotations

import time
import warnings
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch
from torch import nn

from mulvprl.errors import MulvprlError

FORMATS = ("onnx", "torchscript")
BUDGET_BYTES = 8 * 1024 * 1024  # the Crazyflie AI-deck's 8 MB HyperRAM


def onnxruntime_available() -> bool:
    """True when the optional `export` extra (onnx, onnxruntime) is installed."""
    try:
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError:
        return False
    return True


def _require_onnxruntime() -> None:
    if not onnxruntime_available():
        raise MulvprlError(
            "format=onnx: needs onnx and onnxruntime (pip install 'mulvprl[export]')"
        )


@contextmanager
def _lightning_tracing(graph: nn.Module) -> Iterator[None]:
    """A LightningModule's `trainer` property raises when detached, which breaks jit.trace's
    attribute scan; Lightning's own flag for scripting silences it."""
    flagged = [m for m in graph.modules() if hasattr(m, "_jit_is_scripting")]
    for m in flagged:
        m._jit_is_scripting = True
    try:
        yield
    finally:
        for m in flagged:
            m._jit_is_scripting = False


def export_graph(
    graph: nn.Module,
    example: torch.Tensor,
    path: Path,
    fmt: str,
    input_name: str,
    output_names: Sequence[str],
) -> Path:
    """Write `graph` traced on `example` as ONNX (opset 17, batch dimension dynamic) or
    TorchScript; the graph is put in eval mode first."""
    if fmt not in FORMATS:
        raise MulvprlError(f"format={fmt}: expected one of {', '.join(FORMATS)}")
    graph = graph.eval()
    path.parent.mkdir(parents=True, exist_ok=True)
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript-based exporter's deprecation notes
        if fmt == "torchscript":
            with _lightning_tracing(graph):
                torch.jit.trace(graph, example, check_trace=False).save(str(path))
            return path
        _require_onnxruntime()
        # The TorchScript-based exporter needs no onnxscript and handles GRU/LSTM at batch 1.
        torch.onnx.export(
            graph,
            (example,),
            str(path),
            input_names=[input_name],
            output_names=list(output_names),
            opset_version=17,
            dynamo=False,
        )
    return path


class Runner:
    """Runs an exported file on numpy inputs: ONNX Runtime (one thread) or TorchScript."""

    def __init__(self, path: Path, threads: int = 1) -> None:
        self.path = Path(path)
        if self.path.suffix == ".onnx":
            _require_onnxruntime()
            import onnxruntime as ort

            options = ort.SessionOptions()
            options.intra_op_num_threads = threads
            options.inter_op_num_threads = 1
            self.session = ort.InferenceSession(
                str(self.path), options, providers=["CPUExecutionProvider"]
            )
            self.input_name = self.session.get_inputs()[0].name
            self.script = None
        else:
            self.session = None
            self.script = torch.jit.load(str(self.path)).eval()

    def __call__(self, x: np.ndarray) -> list[np.ndarray]:
        if self.session is not None:
            return list(self.session.run(None, {self.input_name: x.astype(np.float32)}))
        with torch.inference_mode():
            out = self.script(torch.from_numpy(x))
        out = out if isinstance(out, tuple | list) else (out,)
        return [o.numpy() for o in out]


def torch_outputs(graph: nn.Module, x: np.ndarray) -> list[np.ndarray]:
    """The PyTorch reference outputs of a graph on numpy inputs."""
    with torch.inference_mode():
        out = graph.eval()(torch.from_numpy(x))
    out = out if isinstance(out, tuple | list) else (out,)
    return [o.numpy() for o in out]


def max_abs_difference(graph: nn.Module, runner: Runner, inputs: Iterable[np.ndarray]) -> float:
    """Largest |exported − PyTorch| over all outputs of all `inputs` (each one batch-1 input)."""
    worst = 0.0
    for x in inputs:
        for a, b in zip(runner(x), torch_outputs(graph, x), strict=True):
            worst = max(worst, float(np.max(np.abs(a - b))))
    return worst


def frames_per_second(runner: Runner, x: np.ndarray, min_seconds: float = 1.0) -> float:
    """Calls per second on `x` after one warm-up call, timed for at least `min_seconds`."""
    runner(x)
    count, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < min_seconds or count < 3:
        runner(x)
        count += 1
    return count / elapsed


def quantize_int8(source: Path, target: Path, calibration: Sequence[np.ndarray]) -> Path:
    """Static int8 quantisation (QDQ, per-channel weights) calibrated on real inputs; ops ONNX
    Runtime cannot quantise (the GRU) stay float. Weights use 7 bits (`reduce_range`): x86 CPUs
    without VNNI saturate the 8-bit products (an AVX2 EPYC erred by 0.2 instead of 0.01)."""
    _require_onnxruntime()
    from onnxruntime.quantization import (
        CalibrationDataReader,
        QuantFormat,
        QuantType,
        quantize_static,
    )
    from onnxruntime.quantization.shape_inference import quant_pre_process

    class Reader(CalibrationDataReader):
        def __init__(self, name: str) -> None:
            self.items = iter([{name: x.astype(np.float32)} for x in calibration])

        def get_next(self) -> dict[str, np.ndarray] | None:
            return next(self.items, None)

    import onnx

    name = onnx.load(str(source)).graph.input[0].name
    prepared = target.with_name(f".{target.stem}.pre.onnx")
    quant_pre_process(str(source), str(prepared), skip_symbolic_shape=True)
    quantize_static(
        str(prepared),
        str(target),
        Reader(name),
        quant_format=QuantFormat.QDQ,
        per_channel=True,
        activation_type=QuantType.QInt8,
        weight_type=QuantType.QInt8,
        reduce_range=True,
    )
    prepared.unlink(missing_ok=True)
    return target
