"""Training precision: float32 by default; with mixed_precision=true, bfloat16 autocast only where
the hardware has it natively."""

from __future__ import annotations

import pytest
import torch
from shared import compose_config

from mulvprl.precision import auto_precision


@pytest.fixture
def cpu_bf16(monkeypatch: pytest.MonkeyPatch):
    def set_native(native: bool) -> None:
        monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: native, raising=False)
        monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: False, raising=False)
        monkeypatch.setattr(torch.cuda, "is_available", lambda: False)

    return set_native


@pytest.mark.parametrize(("native", "expected"), [(True, "bf16-mixed"), (False, "32-true")])
def test_mixed_precision_follows_native_bf16_on_the_cpu(cpu_bf16, native: bool, expected) -> None:
    cpu_bf16(native)
    assert auto_precision("cpu") == expected
    assert auto_precision("auto") == expected
    cfg = compose_config("data.root=/x", "trainer=cpu", "mixed_precision=true")
    assert cfg.trainer.precision == expected


def test_float32_is_the_default_even_where_bf16_is_native(cpu_bf16) -> None:
    cpu_bf16(True)
    assert auto_precision("cpu", mixed=False) == "32-true"
    for trainer in ("default", "cpu", "gpu", "ddp", "ddp_cpu"):
        cfg = compose_config("data.root=/x", f"trainer={trainer}")
        assert cfg.trainer.precision == "32-true", trainer


def test_gpu_precision_follows_the_gpu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation=True: False)
    assert auto_precision("gpu") == "32-true"  # e.g. a V100: no native bfloat16
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation=True: True)
    assert auto_precision("gpu") == "bf16-mixed"
    assert auto_precision("auto") == "bf16-mixed"


def test_other_accelerators_and_explicit_settings_keep_float32_or_what_is_asked() -> None:
    assert auto_precision("mps") == "32-true"
    cfg = compose_config("data.root=/x", "mixed_precision=true", "trainer.precision=16-mixed")
    assert cfg.trainer.precision == "16-mixed"
