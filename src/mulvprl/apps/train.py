"""mulvprl-train: run the stages of one system on one dataset, resumably, then test.

The run directory is deterministic (see conf/hydra/default.yaml): rerunning the same command
continues from the unfinished stage's last.ckpt; a finished run only says where its results are.
`main` returns the final stage's validation metric named by `optimized_metric`, for a sweeper
(conf/hparams_search/).
"""

from __future__ import annotations

import copy
import logging
import math
import shutil
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import instantiate
from lightning.pytorch.accelerators import CPUAccelerator
from lightning.pytorch.utilities import rank_zero_only
from omegaconf import DictConfig, ListConfig, OmegaConf, open_dict

from mulvprl.allocator import keep_freed_memory, return_freed_memory
from mulvprl.apps.cli import hydra_app
from mulvprl.apps.console import (
    PhaseTimer,
    StageSummary,
    next_steps,
    route_lightning_logs,
)
from mulvprl.apps.loggers import LogJob, build_loggers, finish_loggers, run_tags
from mulvprl.apps.report import print_results
from mulvprl.checkpoints import load_policy, load_trained
from mulvprl.control.dagger import DaggerFlights, fly_visits
from mulvprl.datamodules import simulator_options
from mulvprl.errors import MulvprlError, exit_on_user_error
from mulvprl.evaluation.calibration import calibrate, calibration_metrics, write_calibration
from mulvprl.lightning_modules import (
    AtomicCheckpointIO,
    BestCheckpoint,
    ResumeState,
    RunConfig,
    ValidationRecord,
)
from mulvprl.lightning_modules.flight_validation import PROGRESS, FlightValidation
from mulvprl.memory import GIB, estimate, plan_checkpointing
from mulvprl.models import count_parameters, trainable_parameters
from mulvprl.run_dir import (
    LOCK_FILE,
    METRICS_FILE,
    STAGE_DONE_FILE,
    checkpoint_step,
    discard_failed_start,
    read_json,
    resumable_checkpoint,
    run_lock,
    write_json_atomic,
)
from mulvprl.sim import Camera, World, named_world
from mulvprl.sim.dagger import (
    RoundSummary,
    collision_rule,
    read_round,
    recorded_options,
    recorded_worlds,
    write_round,
)
from mulvprl.sim.options import RecorderOptions
from mulvprl.sim.recorder import dataset_worlds
from mulvprl.tasks import TESTING, TRAINING, VALIDATION

log = logging.getLogger(__name__)
DAGGER_STREAMS = 16  # DAgger flights flown at once (one batched policy call per step)
# Expected here, so not worth a user's attention: stage II keeps its frozen backbone in eval mode
# on purpose, and the best and the last checkpoint share the stage folder.
warnings.filterwarnings("ignore", message=r"Found \d+ module\(s\) in eval mode")
warnings.filterwarnings("ignore", message=r"Checkpoint directory .* exists and is not empty")


def stage_trainer_config(cfg: DictConfig, stage_cfg: DictConfig) -> DictConfig:
    """`trainer.<key>` applies to every stage; a stage's own value fills the keys left null."""
    merged = copy.deepcopy(cfg.trainer)
    with open_dict(merged):
        for key, value in (stage_cfg.get("trainer") or {}).items():
            if merged.get(key) is None:
                merged[key] = value
    return merged


def build_callbacks(
    cfg: DictConfig,
    stage: str,
    stage_dir: Path,
    monitor: str,
    mode: str,
    config: dict[str, Any],
    record: ValidationRecord,
    summary: bool = False,
    extra: Sequence[pl.Callback] = (),
) -> list[pl.Callback]:
    callbacks: list[pl.Callback] = [StageSummary(stage)] if summary else []
    callbacks += extra
    for name, callback_cfg in (cfg.callbacks or {}).items():
        callback = instantiate(callback_cfg)
        if name == "best_checkpoint":
            callback = callback(dirpath=str(stage_dir), monitor=monitor, mode=mode)
        elif name == "last_checkpoint":
            callback = callback(dirpath=str(stage_dir))
        elif name == "progress_bar" and not isinstance(callback, pl.Callback):
            callback = callback(stage=stage)
        callbacks.append(callback)
    # The checkpoint Lightning tests with ckpt_path="best" is the first ModelCheckpoint.
    callbacks.sort(
        key=lambda c: not isinstance(c, pl.callbacks.ModelCheckpoint) or c.monitor is None
    )
    return [*callbacks, ResumeState(), RunConfig(config, stage), record]


def recorder_options(cfg: DictConfig, key: str) -> RecorderOptions | None:
    """The recorder options of the run's simulator data: `data.simulate`'s (the datamodule
    refuses a dataset recorded otherwise), else the dataset's recording.json, with `<key>.scale`
    and `<key>.seed` where set (alone they stand for a dataset recorded with every lever at its
    default). None: nothing says how the data were recorded."""
    data, node = cfg.data, cfg[key]
    size = {"width": int(data.width), "height": int(data.height)}
    simulate = data.get("simulate")
    if simulate is not None:
        simulate = OmegaConf.to_container(simulate, resolve=True)
        options = simulator_options(simulate, size["width"], size["height"])
    else:
        options = recorded_options(Path(data.root))
    given = {k: node.get(k) for k in ("scale", "seed") if node.get(k) is not None}
    if options is None:
        if len(given) < 2:
            return None
        return RecorderOptions.from_mapping({**given, **size}, where=f"{key}.")
    return RecorderOptions.from_mapping({**options.as_dict(), **given}, where=f"{key}.")


def sim_worlds(key: str, spec: Any, split: str, options: RecorderOptions | None) -> list[World]:
    """`<key>.worlds` as worlds: an integer N is the first N worlds of `split` that the recorder
    flies with `options` (null: all of them), a list names worlds."""
    if isinstance(spec, str) or not (spec is None or isinstance(spec, int)):
        return [named_world(str(name)) for name in spec]
    if spec is not None and spec < 1:
        raise MulvprlError(f"{key}.worlds={spec}: expected a positive count or a list of names")
    if options is None:
        raise MulvprlError(
            f"{key}.scale/seed: null (the data config simulates nothing and the dataset has no "
            f"recording.json); set them to the scale and seed the dataset was recorded with, or "
            f"{key}.worlds to a list of named worlds"
        )
    return list(dataset_worlds(options.scale, options.seed, options)[split][:spec])


def flight_validation(cfg: DictConfig) -> FlightValidation | None:
    """The closed-loop validation of `cfg.flight_validation` (None when disabled)."""
    key = "flight_validation"
    node = cfg.get(key)
    if not node or not node.enabled:
        return None
    options = None if isinstance(node.worlds, ListConfig) else recorder_options(cfg, key)
    worlds = sim_worlds(key, node.worlds, VALIDATION, options)
    data = OmegaConf.to_container(cfg.data, resolve=True)
    return FlightValidation(worlds, data, float(node.time_limit_s), seed=int(cfg.seed))


def fit_in_memory(
    cfg: DictConfig,
    what: str,
    module: pl.LightningModule,
    trainer: pl.Trainer,
    datamodule: pl.LightningDataModule,
) -> None:
    """On CPU: checkpoint the encoders' activations where a training step would exceed
    `memory.budget_gb` (shared by the processes of a run), or stop before training where even
    that does not fit (mulvprl.memory)."""
    if not isinstance(trainer.accelerator, CPUAccelerator):
        return
    data = cfg.data
    height, width = datamodule.image_size
    cache = datamodule.frame_cache_bytes() if hasattr(datamodule, "frame_cache_bytes") else 0
    estimated = estimate(
        module, data.batch_size, data.history + 1, (height, width), data.future, cache
    )
    budget = cfg.memory.budget_gb / max(1, trainer.num_devices)
    on = plan_checkpointing(module, estimated, budget, cfg.memory.checkpointing, what)
    if on and cfg.get("keep_freed_memory", False):
        return_freed_memory()  # a heap without mmap fragments under recomputation
    log.info(
        f"{what}: estimated peak memory {estimated.total(on) / GIB:.1f} GiB"
        + (f" with activation checkpointing ({estimated.total() / GIB:.1f} without)" if on else "")
    )


def stable_best(best_model_path: str, stage_dir: Path) -> str:
    """`<stage>/best.ckpt` (the same file as Lightning's `best-NNN.ckpt`, and a name that stays
    valid when the best changes); `last.ckpt` for a stage without a best checkpoint."""
    stable = stage_dir / BestCheckpoint.STABLE_NAME
    if best_model_path and stable.is_file():
        return str(stable)
    return best_model_path or str(stage_dir / "last.ckpt")


def train(
    cfg: DictConfig, run_dir: Path, timer: PhaseTimer | None = None, label: str = ""
) -> dict[str, Any]:
    """Fit every stage of `cfg.stages` in order, test the last one, write metrics.json. `label`
    prefixes the stage names in timings and logger runs (a DAgger round's `round1/`)."""
    timer = timer or PhaseTimer()
    # Under DDP every process runs this function; only the first one writes run files.
    is_main = rank_zero_only.rank == 0
    run_dir.mkdir(parents=True, exist_ok=True)
    metrics_path = run_dir / METRICS_FILE
    if not cfg.resume:
        if is_main:
            for name in cfg.stages:
                shutil.rmtree(run_dir / name, ignore_errors=True)
            metrics_path.unlink(missing_ok=True)
    elif metrics_path.is_file():
        log.info(f"Run already finished; results in {metrics_path} (resume=false to train again)")
        return read_json(metrics_path) or {}

    if cfg.get("keep_freed_memory", False):
        keep_freed_memory()
    run_info = {"system": cfg.system, "data": cfg.data.name, "seed": cfg.seed}
    config = OmegaConf.to_container(cfg, resolve=True)
    datamodule = instantiate(cfg.data)
    best: dict[str, str] = {}
    final = list(cfg.stages)[-1]
    module = trainer = None
    for name, stage_cfg in cfg.stages.items():
        stage_dir = run_dir / name
        done = read_json(stage_dir / STAGE_DONE_FILE)
        if done is not None:
            best[name] = done["best_checkpoint"]
            log.info(f"Stage {name} already finished; best checkpoint {best[name]}")
            if name != final:
                continue
        pl.seed_everything(cfg.seed, workers=True)
        extra = (
            {"backbone_checkpoint": best[stage_cfg.init_from]} if stage_cfg.get("init_from") else {}
        )
        module = instantiate(stage_cfg.module, **extra)
        # A resumed stage continues its logs from its checkpoint's step.
        if done is None:
            resume_from = resumable_checkpoint(stage_dir)
            resume_step = checkpoint_step(resume_from) if resume_from else None
        else:  # the final stage, tested again: its training rows stay, its test rows go
            resume_from, last = None, stage_dir / "last.ckpt"
            resume_step = checkpoint_step(last) if last.is_file() else None
        job = LogJob(stage_dir, run_dir, label + name, name, run_info, tags=run_tags(config))
        loggers = build_loggers(cfg.get("logger"), job, resume_step)
        for logger in loggers:
            logger.log_hyperparams(config)
        trainer_cfg = stage_trainer_config(cfg, stage_cfg)
        record = ValidationRecord()
        monitor, mode = stage_cfg.monitor, stage_cfg.get("mode", "min")
        flights = flight_validation(cfg) if name == final else None
        if flights is not None and cfg.flight_validation.monitor:
            monitor, mode = PROGRESS, "max"
        trainer = instantiate(
            trainer_cfg,
            default_root_dir=str(stage_dir),
            callbacks=build_callbacks(
                cfg,
                name,
                stage_dir,
                monitor,
                mode,
                config,
                record,
                summary=bool(trainer_cfg.get("enable_model_summary", True)),
                extra=[flights] if flights is not None else [],
            ),
            logger=loggers or False,
            plugins=[AtomicCheckpointIO()],
        )
        if done is None:
            what = f"experiment={run_info['system']} data={cfg.data.name} stage {name}"
            fit_in_memory(cfg, what, module, trainer, datamodule)
            with timer(label + name, "fit"):
                trainer.fit(module, datamodule=datamodule, ckpt_path=resume_from)
            precompute = getattr(module, "precompute_seconds", None)
            if precompute is not None:
                timer.phases.append((label + name, "  of which features", precompute))
            best[name] = stable_best(trainer.checkpoint_callback.best_model_path, stage_dir)
            if is_main:
                done = {"best_checkpoint": best[name], "validation": record.metrics}
                write_json_atomic(stage_dir / STAGE_DONE_FILE, done)
        if name != final:
            finish_loggers(trainer.loggers)

    with timer(label + final, "test"):
        results = trainer.test(module, datamodule=datamodule, ckpt_path=best[final])[0]
    finish_loggers(trainer.loggers)
    metrics = {
        **run_info,
        "params/total": count_parameters(module, keras_style=True),
        "params/trainable": trainable_parameters(module),
        "checkpoints": best,
        **{k: float(v) for k, v in sorted(results.items())},
        **{f"test/{k}": v for k, v in scored_frames(trainer, datamodule).items()},
    }
    if is_main and cfg.get("calibrate_coll", False):
        with timer(label + final, "calibrate"):
            metrics.update(calibrate_final(cfg, best[final], datamodule, trainer))
    if is_main:
        write_json_atomic(metrics_path, metrics)
    return metrics


def calibrate_final(
    cfg: DictConfig, ckpt: str, datamodule: Any, trainer: pl.Trainer
) -> dict[str, Any]:
    """Fit p_coll's temperature on the validation split with the final best checkpoint (the
    weights just tested) and write it beside that checkpoint; metrics.json's calibration/*."""
    trained = load_trained(ckpt)
    precision = cfg.trainer.get("precision") or "32-true"
    device = trainer.strategy.root_device
    result = calibrate(trained.module, datamodule, device, precision, VALIDATION, (TESTING,))
    if result is None:
        log.info("calibrate_coll: %s has no collision head; nothing to calibrate", cfg.system)
        return {}
    path = write_calibration(ckpt, result, system=cfg.system, data=cfg.data.name)
    numbers = calibration_metrics(result)
    log.info(
        "p_coll temperature %.4g (validation ECE %.4f -> %.4f, test %.4f -> %.4f) -> %s",
        result["temperature"],
        numbers["calibration/validation_ece_before"],
        numbers["calibration/validation_ece_after"],
        numbers.get("calibration/testing_ece_before", math.nan),
        numbers.get("calibration/testing_ece_after", math.nan),
        path,
    )
    return {**numbers, "calibration_file": str(path)}


def scored_frames(trainer: pl.Trainer, datamodule: Any) -> dict[str, int | str]:
    """Which test frames the metrics are over, so a comparison can tell whether two runs' numbers
    compare: all of them, or the first batches of every process under `limit_test_batches`
    (DistributedSampler deals sample i to process i mod world size)."""
    batches = trainer.num_test_batches[0]
    tested = batches * datamodule.eval_batch_size * trainer.world_size
    return datamodule.scored_frames("testing", int(tested) if math.isfinite(tested) else None)


def dagger_rounds(cfg: DictConfig) -> int:
    rounds = int((cfg.get("dagger") or {}).get("rounds") or 0)
    if rounds < 0:
        raise MulvprlError(f"dagger.rounds={rounds}: expected 0 (no DAgger) or more rounds")
    return rounds


def round_dir(run_dir: Path, index: int) -> Path:
    """A DAgger round's own run directory (its stages, metrics.json; its dataset in data/)."""
    return run_dir / f"round{index}"


def round_config(cfg: DictConfig, data_root: Path | None) -> DictConfig:
    """The run config of one DAgger round: resumed where it stopped, on its own dataset."""
    out = copy.deepcopy(cfg)
    with open_dict(out):
        out.resume = True
        if data_root is not None:
            out.data.root = str(data_root)
    return out


def check_recorded(worlds: list[World], root: Path, node: DictConfig) -> None:
    """The worlds DAgger flies must be the dataset's training worlds (where its meta.json files
    name them): other worlds' states would be labelled for geometry the data never saw."""
    recorded = recorded_worlds(root)
    if recorded and (unknown := sorted({w.name for w in worlds} - recorded)):
        raise MulvprlError(
            f"dagger.scale={node.scale}, dagger.seed={node.seed}: world {unknown[0]} is not one "
            f"of {root}'s training worlds ({', '.join(sorted(recorded))}); set them to the "
            "scale and seed the dataset was recorded with"
        )


def dagger_data(
    cfg: DictConfig,
    index: int,
    out: Path,
    previous: Path,
    ckpt: str,
    worlds: list[World],
    options: RecorderOptions | None,
) -> RoundSummary:
    """Round `index`'s dataset at `out` (kept when a finished one is there): `previous` plus the
    states that the policy of `ckpt` visits in `worlds`, rendered and labelled as the recorder
    does with `options` (its defaults where None)."""
    done = read_round(out)
    if done is not None:
        return done
    node = cfg.dagger
    if index == 1:
        check_recorded(worlds, previous, node)
    flights = DaggerFlights(
        int(node.flights_per_world), float(node.time_limit_s), float(node.trap_time_s)
    )
    count = len(worlds) * flights.flights_per_world
    # Flown as mulvprl-fly flies it: p_coll calibrated where calibrate_coll=true left a file.
    policy = load_policy(ckpt, streams=min(count, DAGGER_STREAMS), calibration="auto").policy
    camera = Camera(width=int(cfg.data.width), height=int(cfg.data.height), noise_std=2.0)
    visits = fly_visits(policy, worlds, camera, flights, seed=[int(cfg.seed), index])
    options = options or RecorderOptions(width=camera.width, height=camera.height)
    summary = write_round(
        out,
        previous,
        visits,
        index,
        camera,
        int(cfg.seed),
        options.image_format,
        int(node.min_frames),
        collision_rule(options),
        options.randomise if TRAINING in options.apply_to else None,
    )
    log.info(
        f"DAgger round {index}: {summary.experiments} flights, {summary.frames} frames added "
        f"({summary.outcomes})"
    )
    return summary


def train_dagger(cfg: DictConfig, run_dir: Path, timer: PhaseTimer) -> dict[str, Any]:
    """DAgger (docs/training.md): round 0 trains on the data; round r flies round r−1's policy
    through the training worlds, adds the states it visited, labelled by the expert, to the
    training split of a new dataset, and trains again (every stage, or with
    `dagger.retrain=final` the final one on round 0's earlier stages). Each round is a run
    directory of its own, so a rerun continues in the round and stage it was in; the run's
    metrics.json is the last round's, written when every round is done."""
    node, rounds = cfg.dagger, dagger_rounds(cfg)
    if "ddp" in str(cfg.trainer.get("strategy") or ""):
        raise MulvprlError(
            f"dagger.rounds={rounds}: DAgger flies and writes its data in one process; train it "
            "without DDP (trainer=default)"
        )
    if node.retrain not in ("all", "final"):
        raise MulvprlError(f"dagger.retrain={node.retrain}: expected all or final")
    metrics_path = run_dir / METRICS_FILE
    if not cfg.resume:
        for index in range(rounds + 1):
            shutil.rmtree(round_dir(run_dir, index), ignore_errors=True)
        metrics_path.unlink(missing_ok=True)
    elif metrics_path.is_file():
        log.info(f"Run already finished; results in {metrics_path} (resume=false to train again)")
        return read_json(metrics_path) or {}
    options = recorder_options(cfg, "dagger")
    worlds = sim_worlds("dagger", node.worlds, TRAINING, options)
    if (Path(cfg.data.root) / TRAINING).is_dir():  # else recorded by round 0, checked after it
        check_recorded(worlds, Path(cfg.data.root), node)
    final = list(cfg.stages)[-1]
    data_root, metrics, added = None, {}, []
    for index in range(rounds + 1):
        here = round_dir(run_dir, index)
        if index:
            previous = data_root or Path(cfg.data.root)
            data_root = here / "data"
            with timer(f"round{index}", "DAgger flights, data"):
                ckpt = metrics["checkpoints"][final]
                summary = dagger_data(cfg, index, data_root, previous, ckpt, worlds, options)
                added.append(summary)
            if node.retrain == "final":
                for name in list(cfg.stages)[:-1]:
                    done = round_dir(run_dir, index - 1) / name / STAGE_DONE_FILE
                    if not (here / name / STAGE_DONE_FILE).is_file():
                        (here / name).mkdir(parents=True, exist_ok=True)
                        shutil.copyfile(done, here / name / STAGE_DONE_FILE)
        metrics = train(round_config(cfg, data_root), here, timer, label=f"round{index}/")
    metrics = {
        **metrics,
        "dagger/rounds": rounds,
        "dagger/experiments": sum(s.experiments for s in added),
        "dagger/frames": sum(s.frames for s in added),
    }
    write_json_atomic(metrics_path, metrics)
    return metrics


def locked_train(
    cfg: DictConfig, run_dir: Path, timer: PhaseTimer, log_file: str
) -> dict[str, Any]:
    """`train` holding the run directory's lock; a start that fails before its first checkpoint
    leaves no run folder behind. DDP's other ranks join the rank-0 process that holds the lock."""
    rounds = dagger_rounds(cfg)
    run = train_dagger if rounds else train
    if rank_zero_only.rank != 0:
        return run(cfg, run_dir, timer)
    with run_lock(run_dir):
        try:
            return run(cfg, run_dir, timer)
        except Exception:
            own = [".hydra", log_file, *cfg.stages, "wandb", LOCK_FILE]
            own += [round_dir(run_dir, r).name for r in range(rounds + 1)] if rounds else []
            if discard_failed_start(run_dir, Path(cfg.paths.output_dir), own):
                log.info(f"Removed {run_dir}: the run failed before its first checkpoint")
            raise


def optimized_value(cfg: DictConfig, run_dir: Path) -> float | None:
    """The final stage's last validation value of `cfg.optimized_metric` (None when unset), as
    its done.json stores it: the same for a run just trained, resumed or finished long ago."""
    name = cfg.get("optimized_metric")
    if name is None:
        return None
    rounds = dagger_rounds(cfg)
    done_path = (round_dir(run_dir, rounds) if rounds else run_dir) / list(cfg.stages)[-1]
    done_path = done_path / STAGE_DONE_FILE
    stored = (read_json(done_path) or {}).get("validation")
    if stored is None:
        raise MulvprlError(
            f"{done_path}: no validation metrics stored (a run of an older mulvprl, or one not "
            "finished); resume=false trains it again"
        )
    if name not in stored:
        raise MulvprlError(
            f"optimized_metric={name}: not a validation metric of the final stage "
            f"(expected one of {', '.join(sorted(stored)) or 'none: it was never validated'})"
        )
    return float(stored[name])


@hydra_app("train")
def main(cfg: DictConfig) -> float | None:
    route_lightning_logs()
    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    log_file = f"{hydra_cfg.job.name}.log"
    timer = PhaseTimer()

    def train_and_measure() -> tuple[dict[str, Any], float | None]:
        metrics = locked_train(cfg, run_dir, timer, log_file)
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
            print("\n".join(next_steps(run_dir, checkpoints, list(cfg.stages)[-1])))
    return value


if __name__ == "__main__":
    main()
