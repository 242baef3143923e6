"""The default trainer precision follows the hardware: bfloat16 autocast only where it is native."""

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
def test_cpu_precision_follows_native_bf16(cpu_bf16, native: bool, expected: str) -> None:
    cpu_bf16(native)
    assert auto_precision("cpu") == expected
    assert auto_precision("auto") == expected
    assert compose_config("data.root=/x", "trainer=cpu").trainer.precision == expected


def test_gpu_precision_follows_the_gpu(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation=True: False)
    assert auto_precision("gpu") == "32-true"  # e.g. a V100: no native bfloat16
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation=True: True)
    assert auto_precision("gpu") == "bf16-mixed"
    assert auto_precision("auto") == "bf16-mixed"


def test_other_accelerators_and_explicit_settings_keep_float32_or_what_is_asked() -> None:
    assert auto_precision("mps") == "32-true"
    cfg = compose_config("data.root=/x", "trainer.precision=32-true")
    assert cfg.trainer.precision == "32-true"
