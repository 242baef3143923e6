"""`keep_freed_memory`: freed large tensors stay in the process for reuse (glibc Linux), so a
training step does not fault its activations in afresh; elsewhere it changes nothing."""

from __future__ import annotations

import subprocess
import sys

import pytest
from shared import compose_config

from mulvprl.allocator import keep_freed_memory

PROBE = """
import sys, torch
from mulvprl.allocator import keep_freed_memory

def rss_mib():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024

kept = keep_freed_memory() if sys.argv[1] == "keep" else False
before = rss_mib()
x = torch.ones(64 * 2**20)  # 256 MiB, touched
del x
print(kept, rss_mib() - before)
"""


def retained_mib(mode: str) -> tuple[bool, float]:
    out = subprocess.run(
        [sys.executable, "-c", PROBE, mode], capture_output=True, text=True, check=True
    )
    kept, mib = out.stdout.split()
    return kept == "True", float(mib)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc only")
def test_freed_tensors_stay_in_the_process_only_when_asked() -> None:
    kept, retained = retained_mib("keep")
    if not kept:
        pytest.skip("not glibc: keep_freed_memory is a no-op here")
    assert retained > 200
    assert retained_mib("default") == (False, pytest.approx(0, abs=50))


def test_it_is_a_no_op_off_linux(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "platform", "darwin")
    assert keep_freed_memory() is False


def test_the_train_config_turns_it_on() -> None:
    assert compose_config("data.root=/x").keep_freed_memory is True
