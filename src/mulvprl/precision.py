"""Mixed precision: bfloat16 autocast where the hardware computes it natively (opt-in,
`mixed_precision=true`), with the precision-sensitive parts (embeddings, projections, heads,
losses) kept in float32."""

from __future__ import annotations

import torch
from torch import Tensor


def at_least_float32(x: Tensor) -> Tensor:
    """`x` as float32, or as is if it is already float32 or wider (float64 in the tests)."""
    return x.to(torch.promote_types(x.dtype, torch.float32))


def native_bf16(device: str) -> bool:
    """Whether `device` ("cpu" or "cuda") has bfloat16 arithmetic units, not an emulation."""
    if device == "cuda":
        if not torch.cuda.is_available():
            return False
        try:
            return torch.cuda.is_bf16_supported(including_emulation=False)
        except TypeError:  # torch < 2.3 has no emulation to exclude
            return torch.cuda.is_bf16_supported()
    checks = ("_is_avx512_bf16_supported", "_is_amx_tile_supported")
    return any(getattr(torch.cpu, name, lambda: False)() for name in checks)


def auto_precision(accelerator: str, mixed: bool = True) -> str:
    """`trainer.precision` for `accelerator`: with `mixed`, "bf16-mixed" where bfloat16 is native
    (Ampere or newer GPUs; CPUs with AVX512-BF16 or AMX, where the MulVPRL step is ~2.5× faster
    than float32, docs/BENCHMARKS.md), else "32-true". Losses and heads stay float32 either way.

    The train config passes `mixed=${mixed_precision}`, false by default: bf16-trained quickstart
    models flew the simulator's corridors worse than float32 ones in all four seeds compared."""
    if not mixed:
        return "32-true"
    if accelerator in ("gpu", "cuda") or (accelerator == "auto" and torch.cuda.is_available()):
        device = "cuda"
    elif accelerator in ("cpu", "auto"):
        device = "cpu"
    else:
        return "32-true"
    return "bf16-mixed" if native_bf16(device) else "32-true"
