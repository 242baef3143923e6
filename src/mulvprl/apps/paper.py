"""mulvprl-paper: the paper's comparison in one command (docs/RESULTS.md).

Every system × every seed through one `mulvprl-train --multirun` with the protocol preset
(conf/protocol/), then the Table 6 runs (mirrored training data), then per-frame test predictions
of every finished run (mulvprl-eval's predictions.csv), then docs/RESULTS.md; with `--fly`, every
finished run's policy flown through the held-out suite and the Table 7 analogue (docs/flight.md).
Each phase skips what is done, so rerunning the command after an interruption continues where it
stopped, in a later session if need be. Plain argparse: the words after the options are
mulvprl-train overrides (`data=hdin data.root=...`, `launcher=slurm`, `trainer.max_steps=...`).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from datetime import datetime, timezone
from pathlib import Path

import torch
from hydra import compose, initialize_config_module
from omegaconf import DictConfig, OmegaConf

from mulvprl.apps.eval import run_eval
from mulvprl.apps.fly import run_suite
from mulvprl.compare import Run, find_runs
from mulvprl.compare.frames import predictions_file
from mulvprl.compare.results import (
    MIRROR_OVERRIDE,
    MIRROR_SYSTEMS,
    ProtocolInfo,
    is_mirrored,
    write_results,
)
from mulvprl.compare.runs import FINISHED
from mulvprl.compare.table7 import load_suite_run, paper_table7, replace_between_markers, table7
from mulvprl.conf import __file__ as conf_init
from mulvprl.errors import MulvprlError, exit_on_user_error
from mulvprl.run_dir import METRICS_FILE, write_json_atomic

SYSTEMS = tuple(sorted(p.stem for p in (Path(conf_init).parent / "experiment").glob("*.yaml")))
RECORD_FILE = "protocol.json"
SCREEN = Path("bench") / "results" / "protocol.json"
SYSTEMS_BENCH = Path("bench") / "results" / "systems.json"


def parse_args(argv: list[str] | None = None) -> tuple[argparse.Namespace, list[str]]:
    parser = argparse.ArgumentParser(
        prog="mulvprl-paper",
        description="Train every system × seed with the paper protocol, one job at a time, "
        "resumably; evaluate them; write docs/RESULTS.md. Other words are mulvprl-train "
        "overrides (e.g. data=hdin data.root=DIR launcher=slurm).",
    )
    parser.add_argument("--systems", nargs="+", default=list(SYSTEMS), metavar="NAME")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument(
        "--mirror-systems",
        nargs="*",
        default=list(MIRROR_SYSTEMS),
        metavar="NAME",
        help="Table 6: also trained with mirrored training data (default: %(default)s)",
    )
    parser.add_argument("--mirror-seeds", nargs="*", type=int, help="default: --seeds")
    parser.add_argument(
        "--protocol", help="conf/protocol preset (default: sim on data=sim, else paper)"
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=os.cpu_count() or 1,
        help="CPU threads of each job (OMP_NUM_THREADS; default: all cores, one job at a time; "
        "with launcher=... the launcher's own setting)",
    )
    parser.add_argument("--out", type=Path, help="protocol folder (default: outputs/paper/DATA)")
    parser.add_argument(
        "--results", type=Path, help="default: docs/RESULTS.md (data=sim), docs/RESULTS-DATA.md"
    )
    parser.add_argument("--bootstrap", type=int, default=2000, help="bootstrap replicates")
    parser.add_argument("--report-only", action="store_true", help="no training: evaluate, write")
    parser.add_argument(
        "--fly",
        action="store_true",
        help="also fly every finished Tables 2-4 run through the held-out suite and write the "
        "Table 7 analogue (OUT/table7.md; data=sim: also docs/flight.md)",
    )
    parser.add_argument("--suite", default="heldout", help="the suite --fly flies")
    parser.add_argument("--flight-seeds", nargs="+", type=int, default=[0], metavar="SEED")
    parser.add_argument(
        "--fly-jobs",
        type=int,
        default=1,
        metavar="N",
        help="runs flown at once by --fly, each in its own process with --threads threads "
        "(keep N x threads at most the number of cores)",
    )
    parser.add_argument(
        "--flight-doc",
        type=Path,
        help="the document whose marked section --fly rewrites (default: docs/flight.md on "
        "data=sim, none otherwise)",
    )
    parser.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    return parser.parse_known_args(argv)


def data_choice(overrides: list[str]) -> str:
    """The `data=` choice among the overrides: sim unless one says otherwise."""
    choices = [o.split("=", 1)[1] for o in overrides if o.startswith("data=")]
    return choices[-1] if choices else "sim"


def train_commands(args: argparse.Namespace, overrides: list[str], out: Path) -> list[list[str]]:
    """The two multiruns: the main protocol, then the Table 6 systems with mirrored data. Seeds
    vary slowest, so an interrupted protocol has every system at the first seeds."""
    base = [sys.executable, "-m", "mulvprl.apps.train", "--multirun"]
    common = [f"protocol={args.protocol}", f"hydra.sweep.dir={out / 'runs'}", "report=false"]
    commands = [
        [*base, _seeds(args.seeds), f"experiment={','.join(args.systems)}", *common, *overrides]
    ]
    mirror_seeds = args.seeds if args.mirror_seeds is None else args.mirror_seeds
    if args.mirror_systems and mirror_seeds:
        mirror = [_seeds(mirror_seeds), f"experiment={','.join(args.mirror_systems)}"]
        commands.append([*base, *mirror, *common, *overrides, MIRROR_OVERRIDE])
    return commands


def _seeds(seeds: list[int]) -> str:
    return "seed=" + ",".join(map(str, seeds))


def run_training(command: list[str], threads: int | None, tick: Callable[[], None]) -> int:
    """The multirun; with Hydra's basic launcher one job at a time, each with `threads` CPU
    threads (None: left to the launcher, e.g. SLURM's cpus_per_task). `tick` runs every minute,
    so that a killed session still records its wall time."""
    names = ("OMP_NUM_THREADS", "MKL_NUM_THREADS")
    threads_env = {k: str(threads) for k in names} if threads is not None else {}
    print("mulvprl-paper: " + " ".join(command[2:]), flush=True)
    process = subprocess.Popen(command, env={**os.environ, **threads_env})
    while True:
        try:
            return process.wait(timeout=60)
        except subprocess.TimeoutExpired:
            tick()


def evaluate_runs(runs_root: Path) -> list[Path]:
    """predictions.csv of each finished run that lacks one: `mulvprl-eval` of the final stage's
    tested checkpoint on the test split, in this process, without pictures."""
    if not runs_root.is_dir():
        return []
    runs, _ = find_runs([runs_root])
    written = []
    for run in runs:
        path = predictions_file(run)
        if path is None or path.is_file():
            continue
        with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
            cfg = compose("eval", overrides=["pictures=false", "maps=[]"])
        # Set after composing: a run folder's name holds '=' and ',' (Hydra override syntax).
        OmegaConf.update(cfg, "ckpt", str(run.metrics["checkpoints"][run.stages[-1].name]))
        OmegaConf.update(cfg, "out_dir", str(path.parent))
        run_eval(cfg)
        written.append(path)
    return written


def _final_checkpoint(run: Run) -> Path:
    return Path(run.metrics["checkpoints"][run.stages[-1].name])


def _shown(path: Path) -> str:
    """`path` relative to the working directory where it lies below it (for the docs)."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def fly_runs(
    runs_root: Path,
    flights_root: Path,
    suite: str,
    flight_seeds: list[int],
    threads: int,
    coll_system: str = "mulvprl",
    jobs: int = 1,
) -> tuple[list[Path], dict[str, str], int]:
    """Fly the final checkpoint of every finished Tables 2-4 run (not Table 6's mirrored ones)
    through `suite`, with mulvprl-fly's defaults, into FLIGHTS/<system>/seed=<s>; a folder with
    metrics.json is done and kept. A system without a collision head flies with the collision
    head of `coll_system`'s run of the same seed, as the paper flew its steering-only baselines
    with MulVPRL's. `jobs` runs fly at once, each in its own process with `threads` threads.
    Returns the suite run folders, per run that cannot fly why, and how many it flew now."""
    if not runs_root.is_dir():
        return [], {}, 0
    runs, _ = find_runs([runs_root])
    finished = [r for r in runs if r.status == FINISHED and not is_mirrored(r)]
    lenders = {r.seed: r for r in finished if r.system == coll_system}
    folders: list[Path] = []
    cannot: dict[str, str] = {}
    todo: dict[str, tuple[DictConfig, Path]] = {}
    for run in sorted(finished, key=lambda r: (r.system, r.seed if r.seed is not None else -1)):
        name = f"{run.system} seed {run.seed}"
        if "test/steer_rmse" not in run.metrics:
            cannot[name] = "no steering head (it flies only as another system's coll_ckpt)"
            continue
        coll_ckpt = None
        if "test/coll_acc" not in run.metrics:
            lender = lenders.get(run.seed)
            if lender is None:
                cannot[name] = f"no collision head, and no finished {coll_system} run of its seed"
                continue
            coll_ckpt = _final_checkpoint(lender)
        folder = flights_root / run.system / f"seed={run.seed}"
        folders.append(folder)
        if not (folder / METRICS_FILE).is_file():
            with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
                seeds = ",".join(map(str, flight_seeds))
                cfg = compose("fly", [f"suite={suite}", f"flight_seeds=[{seeds}]"])
            # Set after composing: run folders' names hold '=' and ',' (Hydra override syntax).
            OmegaConf.update(cfg, "ckpt", str(_final_checkpoint(run)))
            OmegaConf.update(cfg, "coll_ckpt", None if coll_ckpt is None else str(coll_ckpt))
            OmegaConf.update(cfg, "threads", threads)
            todo[name] = (cfg, folder)
    errors: dict[str, str | None] = {}

    def done(name: str, error: str | None) -> None:
        errors[name] = error
        if error is None:
            print(f"mulvprl-paper: flew {name} through {suite} -> {todo[name][1]}", flush=True)

    if jobs <= 1:
        for name, (cfg, folder) in todo.items():
            done(name, _fly_one(cfg, folder))
    else:
        spawn = multiprocessing.get_context("spawn")  # no forked torch thread pools
        with ProcessPoolExecutor(max_workers=jobs, mp_context=spawn) as pool:
            futures = {pool.submit(_fly_one, *todo[name]): name for name in todo}
            for future in as_completed(futures):
                done(futures[future], future.result())
    for name, error in errors.items():
        if error is not None:
            cannot[name] = error
            folders.remove(todo[name][1])
    return folders, cannot, sum(error is None for error in errors.values())


def _fly_one(cfg: DictConfig, folder: Path) -> str | None:
    """Fly one run's suite into `folder`; the user error that stopped it, if one did."""
    # Hydra's record of the flight, so that mulvprl-compare finds it as a run
    (folder / ".hydra").mkdir(parents=True, exist_ok=True)
    OmegaConf.save(cfg, folder / ".hydra" / "config.yaml")
    try:
        run_suite(cfg, folder)
    except MulvprlError as error:
        shutil.rmtree(folder)  # no half-written flight for mulvprl-compare to list
        return str(error)
    return None


def write_table7(
    folders: list[Path],
    cannot: dict[str, str],
    out: Path,
    doc: Path | None,
    systems: list[str],
    made_by: str,
) -> str:
    """OUT/table7.md (and the marked section of `doc`): the Table 7 analogue and the paper's;
    `made_by` says which commands flew them, on what machine and how long."""
    runs = [load_suite_run(folder) for folder in folders]
    lines = [
        made_by,
        "",
        f"Written by `mulvprl-paper --fly` from {len(runs)} suite runs in "
        f"`{_shown(out / 'flights')}`: "
        "each finished Tables 2–4 run's final checkpoint flown once per flight seed through "
        "every world of the suite with mulvprl-fly's defaults (the authors' controller, "
        "V_max 0.2 m/s everywhere). `+mulvprl_coll`: a steering-only system whose speed the "
        "same seed's MulVPRL collision head sets, as the paper flew them. corridor1/2: "
        "flights that reached the end (within 2 m) and the path flown, mean ± sd over "
        "the flights; routes, rooms/offices/dead end, suite: success rates per training "
        "seed, mean ± sd. Paired flights: McNemar's exact test against MulVPRL on the "
        "flights both flew (same training seed, world and flight seed), p Holm-adjusted over "
        "the rows.",
        "",
        *(table7(runs, systems) if runs else ["No suite run yet."]),
        "",
        "The paper's Table 7 (real corridors, Corridor 2 at V_max 0.3 m/s):",
        "",
        *paper_table7(),
    ]
    if cannot:
        lines += ["", "Not flown:", *(f"- {name}: {why}" for name, why in sorted(cannot.items()))]
    text = "\n".join(lines) + "\n"
    (out / "table7.md").write_text(text)
    if doc is not None:
        replace_between_markers(doc, text)
    return text


def training_threads(sessions: list[dict]) -> tuple[int, ...]:
    """The thread counts per job of the sessions that trained (sessions recorded before
    `trained` existed count when they were not --report-only)."""
    trained = [s for s in sessions if s.get("trained", "--report-only" not in s.get("command", ""))]
    return tuple(sorted({int(s["threads"]) for s in trained if s.get("threads") is not None}))


def flight_sessions(record: dict) -> str:
    """Which sessions of the command flew the Table 7 runs, how, on what and how long."""
    flew = [s for s in record["sessions"] if s.get("flown")]
    if not flew:
        return "No flights flown yet."
    parts = [
        f"`{s['command']}` on {s['cpu']} ({s['flown']} suite runs, {s['fly_jobs']} flight "
        f"job(s) at a time with {s['threads']} thread(s) each, {s['fly_s']:.0f} s)"
        for s in flew
    ]
    return "Flown by " + "; ".join(parts) + "."


def protocol_settings(protocol: str, overrides: list[str]) -> dict:
    """Frame size, batch and step budget of the protocol as these overrides compose it."""
    keep = [o for o in overrides if not o.startswith(("hydra.", "launcher="))]
    with initialize_config_module(version_base="1.3", config_module="mulvprl.conf"):
        cfg = compose("train", overrides=[f"protocol={protocol}", *keep])
    data, trainer = cfg.data, cfg.trainer
    return {
        "data": data.name,
        "width": data.width,
        "height": data.height,
        "batch_size": data.batch_size,
        "max_steps": trainer.max_steps,
    }


def cpu_model() -> str:
    try:
        lines = subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()
    except OSError:
        return "unknown CPU"
    names = [line.split(":", 1)[1].strip() for line in lines if line.startswith("Model name")]
    return names[0] if names else "unknown CPU"


def read_json(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.is_file() else None


def run(argv: list[str] | None = None) -> None:
    args, overrides = parse_args(argv)
    unknown = [o for o in overrides if o.startswith("-")]
    if unknown:
        print(f"error: unknown option {unknown[0]} (see mulvprl-paper --help)", file=sys.stderr)
        sys.exit(2)
    data = data_choice(overrides)
    args.protocol = args.protocol or ("sim" if data == "sim" else "paper")
    out = (args.out or Path("outputs") / "paper" / data).resolve()
    results = args.results or Path("docs") / (
        "RESULTS.md" if data == "sim" else f"RESULTS-{data}.md"
    )
    commands = [] if args.report_only else train_commands(args, overrides, out)
    if args.dry_run:
        for command in commands:
            print(" ".join(command[2:]))
        return
    command_line = " ".join(["mulvprl-paper", *(argv if argv is not None else sys.argv[1:])])
    out.mkdir(parents=True, exist_ok=True)
    record_path = out / RECORD_FILE
    record = read_json(record_path) or {"sessions": []}
    session = {"start": datetime.now(timezone.utc).isoformat(timespec="seconds"), "wall_s": 0.0}
    session |= {"command": command_line, "cpu": cpu_model(), "threads": args.threads}
    record["sessions"].append(session)
    start = time.perf_counter()

    def tick() -> None:
        session["wall_s"] = time.perf_counter() - start
        write_json_atomic(record_path, record)

    session["trained"] = bool(commands)
    failed = 0
    with exit_on_user_error():
        launcher = any(o.startswith("launcher=") for o in overrides)
        for command in commands:
            failed += run_training(command, None if launcher else args.threads, tick) != 0
            tick()
        torch.set_num_threads(args.threads)
        evaluate_runs(out / "runs")
        tick()
        info = ProtocolInfo(
            command=command_line,
            cpu=session["cpu"],
            # the flight phase (--fly) has its own time, in the Table 7 analogue
            wall_s=sum(s["wall_s"] - s.get("fly_s", 0.0) for s in record["sessions"]),
            sessions=len(record["sessions"]),
            threads=training_threads(record["sessions"]),
            seeds=tuple(args.seeds),
            protocol=args.protocol,
            settings=protocol_settings(args.protocol, overrides),
            mirror_systems=tuple(args.mirror_systems),
            mirror_seeds=None if args.mirror_seeds is None else tuple(args.mirror_seeds),
        )
        text = write_results(
            out / "runs",
            results,
            info,
            screen=read_json(SCREEN),
            systems_bench=read_json(SYSTEMS_BENCH),
            n_boot=args.bootstrap,
        )
        print(f"mulvprl-paper: wrote {results} ({len(text.splitlines())} lines)")
        if args.fly:
            fly_start = time.perf_counter()
            folders, cannot, flown = fly_runs(
                out / "runs",
                out / "flights",
                args.suite,
                args.flight_seeds,
                args.threads,
                jobs=args.fly_jobs,
            )
            session |= {"fly_s": time.perf_counter() - fly_start, "fly_jobs": args.fly_jobs}
            session["flown"] = flown
            tick()
            doc = args.flight_doc or (Path("docs") / "flight.md" if data == "sim" else None)
            write_table7(folders, cannot, out, doc, args.systems, flight_sessions(record))
            print(f"mulvprl-paper: wrote {out / 'table7.md'}" + (f" and {doc}" if doc else ""))
    if failed:
        raise MulvprlError(f"{failed} training multirun(s) had failed jobs (listed above)")


def main(argv: list[str] | None = None) -> None:
    try:
        run(argv)
    except MulvprlError as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
