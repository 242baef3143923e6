"""mulvprl-train: run the stages of one system on one dataset, resumably, then test.

The run directory is deterministic (see conf/hydra/default.yaml): rerunning the same command
continues from the unfinished stage's last.ckpt; a finished run only says where its results are.
`main` returns the final stage's validation metric named by `optimized_metric`, for a sweeper
(conf/hparams_search/). The training itself is the library's (`mulvprl.training.train_run`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from lightning.pytorch.utilities import rank_zero_only
from omegaconf import DictConfig

from mulvprl.apps.cli import hydra_app
from mulvprl.apps.console import next_steps, route_lightning_logs
from mulvprl.apps.report import print_results
from mulvprl.apps.user_errors import exit_on_user_error
from mulvprl.training import optimized_value, train_run
from mulvprl.training.console import PhaseTimer


@hydra_app("train")
def main(cfg: DictConfig) -> float | None:
    route_lightning_logs()
    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    log_file = f"{hydra_cfg.job.name}.log"
    timer = PhaseTimer()

    def train_and_measure() -> tuple[dict[str, Any], float | None]:
        metrics = train_run(cfg, run_dir, timer, log_file)
        return metrics, optimized_value(cfg, run_dir) if rank_zero_only.rank == 0 else None

    if hydra_cfg.mode == RunMode.MULTIRUN:
        # Let Hydra record a failure and go on with the other jobs (SweepReport lists them).
        metrics, value = train_and_measure()
    else:
        with exit_on_user_error():
            metrics, value = train_and_measure()
    if cfg.report and rank_zero_only.rank == 0:
        print_results(metrics, run_dir)
        if timer.phases:
            print("Timings:\n" + "\n".join(timer.lines()))
        checkpoints = metrics.get("checkpoints") or {}
        if checkpoints:
            collision = "test/coll_acc" in metrics
            print("\n".join(next_steps(run_dir, checkpoints, list(cfg.stages)[-1], collision)))
    return value


if __name__ == "__main__":
    main()
