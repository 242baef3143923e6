"""Keep freed CPU memory in the process for reuse instead of returning it to the OS (glibc).

glibc serves every allocation above 32 MiB with its own mmap and unmaps it when freed, so each
training step faults its activations in again, page by page: at 324×244 the zero-fill of
max-pool's input gradient alone took a fifth of the MulVPRL step. With mmap off and no trimming,
freed blocks are reused: the CPU step is ~1.8× faster (docs/BENCHMARKS.md), and the process keeps
its peak memory instead of returning it between steps.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import sys

log = logging.getLogger(__name__)

# mallopt parameters of glibc's malloc.h
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_MAX = -1, -2, -4


def keep_freed_memory() -> bool:
    """Tell glibc's malloc to reuse freed memory; False (and nothing changed) elsewhere."""
    libc = _glibc()
    if libc is None:
        return False
    ok = (
        libc.mallopt(_M_MMAP_MAX, 0)
        and libc.mallopt(_M_TRIM_THRESHOLD, 2**31 - 1)
        and libc.mallopt(_M_TOP_PAD, 64 << 20)
    )
    if not ok:
        log.warning("mallopt refused a setting; freed memory may still return to the OS")
    return bool(ok)


def return_freed_memory() -> bool:
    """Undo `keep_freed_memory` (glibc's defaults) and hand the freed memory back now.

    For activation checkpointing: its recomputations allocate and free in an order that
    fragments a heap without mmap, which then grew to twice the step's live memory
    (docs/BENCHMARKS.md §8)."""
    libc = _glibc()
    if libc is None:
        return False
    ok = (
        libc.mallopt(_M_MMAP_MAX, 65536)
        and libc.mallopt(_M_TRIM_THRESHOLD, 128 * 1024)
        and libc.mallopt(_M_TOP_PAD, 0)
    )
    libc.malloc_trim(0)
    return bool(ok)


def _glibc() -> ctypes.CDLL | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.gnu_get_libc_version  # noqa: B018  (AttributeError on musl and other C libraries)
    except (OSError, AttributeError):
        return None
    return libc
