"""Multirun bookkeeping: every failed job is listed when the sweep ends (Hydra's sweeper runs all
jobs of a sweep, then re-raises only the first failure)."""

from __future__ import annotations

import atexit
import logging
import sys
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig

from mulvprl.apps.user_errors import find_user_error

log = logging.getLogger(__name__)


class SweepReport(Callback):
    def __init__(self) -> None:
        self.failed: list[tuple[str, str, str]] = []

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        if job_return.status != JobStatus.FAILED or config.hydra.mode != RunMode.MULTIRUN:
            return
        error = job_return._return_value
        reason = str(find_user_error(error) or f"{type(error).__name__}: {error}").splitlines()[0]
        overrides = " ".join(job_return.overrides or [])
        self.failed.append((overrides, config.hydra.runtime.output_dir, reason))
        log.error(f"job failed ({overrides}): {reason}")
        if len(self.failed) == 1:
            atexit.register(self.report)

    def report(self) -> None:
        print(f"\n{len(self.failed)} job(s) of the sweep failed:", file=sys.stderr)
        for overrides, run_dir, reason in self.failed:
            print(f"  {overrides}\n    {run_dir}\n    {reason}", file=sys.stderr)
