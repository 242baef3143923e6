"""Arm comparisons as one resumable study (mulvprl-study; docs/experiments/README.md).

The plan of a study file (compare/study_file.py) is seed-major, so that an interrupted study has
every arm at its first seeds: for each seed, each distinct training once (arms with the same
`train` share it) in its run folder OUT/runs/<arm>/seed=<s>, by a `mulvprl-train` subprocess that
resumes an unfinished run, then each arm's suite flight into OUT/flights/<arm>/seed=<s>, in this
process. A step that is done, in OUT or in the store, is skipped, so a study goes on across
sessions and machines. An arm that names `reuse: OTHER` takes OTHER's stored flights and training
records of the same arm, where OTHER defines it identically on the same suite and flight seeds,
instead of running them again: a new arm is compared with a reference that is not retrained.

The store (results/studies/<name>/ in a checkout) keeps the study file, the training runs' and
flights' small outputs (compare/store.py) and the record of sessions; the arms' table
(compare/study_table.py) is rendered from it alone, into docs/experiments/<name>.md, whose head
the first run writes and whose table `mulvprl-results` rewrites.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mulvprl.compare.documents import begin_marker, end_marker, splice_block
from mulvprl.compare.protocol import SuiteFlight, new_session, run_provenance
from mulvprl.compare.protocol_record import merge_records
from mulvprl.compare.runs import CONFIG_FILE, FINISHED, Run, load_run
from mulvprl.compare.store import collect_flights, collect_runs
from mulvprl.compare.study_file import (
    RECORD_FILE,
    REUSED_FILE,
    STUDIES,
    STUDY_FILE,
    Arm,
    Study,
    block_name,
    check_design,
    load_study,
)
from mulvprl.compare.study_table import study_table
from mulvprl.control.flight_settings import command_line_keys
from mulvprl.errors import MulvprlError
from mulvprl.run_dir import METRICS_FILE, read_json, write_json_atomic
from mulvprl.sim.options import differences
from mulvprl.sim.suite import SEALED, suite_name

Compose = Callable[[str, Sequence[str]], DictConfig]


# --- the plan ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Training:
    """One training run: the arm `key`'s train overrides at `seed`, in `folder`."""

    key: str
    seed: int
    overrides: tuple[str, ...]
    folder: Path

    def command(self) -> list[str]:
        train = [sys.executable, "-m", "mulvprl.apps.train", f"seed={self.seed}"]
        return [*train, *self.overrides, "report=false", f"hydra.run.dir={self.folder}"]

    def done(self) -> bool:
        return (self.folder / METRICS_FILE).is_file()  # mulvprl-train writes it last


@dataclass(frozen=True)
class Flight:
    """One arm's suite flight at `seed`: the final checkpoint of the training run in `run`."""

    arm: str
    seed: int
    suite: str
    flight_seeds: tuple[int, ...]
    overrides: tuple[str, ...]
    run: Path
    folder: Path
    decision: str | None = None  # the sealed suite's: this flight's line of the ledger

    def fly_overrides(self) -> list[str]:
        seeds = ",".join(map(str, self.flight_seeds))
        return [f"suite={self.suite}", f"flight_seeds=[{seeds}]", *self.overrides]


Step = Training | Flight


def plan_study(study: Study, out: Path, seeds: Sequence[int] | None = None) -> list[Step]:
    """Every step, seed-major: at each seed, each arm in the file's order, its training first
    where no earlier arm of the seed trained it."""
    steps: list[Step] = []
    for seed in study.seeds if seeds is None else seeds:
        trained: set[str] = set()
        for arm in study.arms:
            key = study.training(arm)
            run = out / "runs" / key / f"seed={seed}"
            if key not in trained:
                trained.add(key)
                steps.append(Training(key, seed, study.arm(key).train, run))
            folder = out / "flights" / arm.name / f"seed={seed}"
            decision = (
                None
                if study.decision is None
                else f"{study.decision} (study {study.name}, arm {arm.name}, seed {seed})"
            )
            steps.append(
                Flight(
                    arm.name, seed, study.suite, study.flight_seeds, arm.fly, run, folder, decision
                )
            )
    return steps


def pending(steps: Sequence[Step], store: Path, reused: Collection[Path] = ()) -> list[Step]:
    """The steps still to run: a flight not in OUT nor in the store (nor among the store's
    folders `reused` will copy), and the training of a run that one of them flies and that has
    not finished."""
    flights = [s for s in steps if isinstance(s, Flight) and not _flown(s, store, reused)]
    needed = {f.run for f in flights}
    return [
        s
        for s in steps
        if (isinstance(s, Flight) and s in flights)
        or (isinstance(s, Training) and s.folder in needed and not s.done())
    ]


def _flown(flight: Flight, store: Path, reused: Collection[Path] = ()) -> bool:
    stored = stored_flight(flight, store)
    return (
        (flight.folder / METRICS_FILE).is_file()
        or (stored / METRICS_FILE).is_file()
        or stored in reused
    )


def stored_flight(flight: Flight, store: Path) -> Path:
    return store / "flights" / flight.arm / f"seed={flight.seed}"


def describe(step: Step, out: Path) -> str:
    """One line of the plan, as --dry-run prints it."""
    if isinstance(step, Training):
        return f"seed {step.seed}: train {step.key}: mulvprl-train " + " ".join(step.command()[3:])
    run = step.run.relative_to(out) if step.run.is_relative_to(out) else step.run
    fly = " ".join(step.fly_overrides())
    return f"seed {step.seed}: fly {step.arm}: mulvprl-fly {fly} (ckpt: the final one of {run})"


# --- results reused from another study ---------------------------------------------------------


def reusable(study: Study, store: Path, seeds: Sequence[int] | None = None) -> dict[Path, Path]:
    """{destination in `store`: source} of the copies `reuse_stored` makes: for each arm with
    `reuse: OTHER`, OTHER's stored flight of the arm at each of this study's seeds where `store`
    has none, and the training records of the checkpoints it flies. OTHER's store is the sibling
    STORE/../OTHER; it must define the arm identically (its fly overrides and the train
    overrides of the checkpoints it flies) on the same suite and flight seeds, else a
    MulvprlError names the key."""
    copies: dict[Path, Path] = {}
    for arm in study.arms:
        if arm.reuse is None:
            continue
        other, other_store = _reused_study(study, arm, store.parent / arm.reuse)
        key, other_key = study.training(arm), other.training(other.arm(arm.name))
        for seed in study.seeds if seeds is None else seeds:
            flight = other_store / "flights" / arm.name / f"seed={seed}"
            dest = store / "flights" / arm.name / f"seed={seed}"
            if not (flight / METRICS_FILE).is_file() or dest.exists():
                continue
            runs = other_store / "training" / other_key / "runs"
            for run in sorted(runs.glob(f"*/seed={seed}")):
                target = store / "training" / key / "runs" / run.parent.name / run.name
                if not target.exists():
                    copies[target] = run
            copies[dest] = flight
    return copies


def reuse_stored(study: Study, store: Path, seeds: Sequence[int] | None = None) -> list[Path]:
    """Make `reusable`'s copies; the flights copied, each with a REUSED_FILE naming its study."""
    flights = []
    for dest, source in reusable(study, store, seeds).items():
        shutil.copytree(source, dest)
        if dest.is_relative_to(store / "flights"):
            write_json_atomic(dest / REUSED_FILE, {"study": source.parents[2].name})
            flights.append(dest)
    return flights


def _reused_study(study: Study, arm: Arm, other_store: Path) -> tuple[Study, Path]:
    where = f"{study.path}: arms.{arm.name}.reuse"
    if arm.reuse == study.name:
        raise MulvprlError(f"{where}: expected another study than this one ({study.name})")
    if not (other_store / STUDY_FILE).is_file():
        raise MulvprlError(f"{where}: no stored study {arm.reuse} ({other_store / STUDY_FILE})")
    other = load_study(other_store / STUDY_FILE)
    if suite_name(study.suite) == SEALED:
        raise MulvprlError(f"{where}: the sealed suite's flights are flown for one decision each")
    if (suite_name(other.suite), other.flight_seeds) != (
        suite_name(study.suite),
        study.flight_seeds,
    ):
        raise MulvprlError(
            f"{where}: {other.name} flew the {other.suite} suite at flight seeds "
            f"{list(other.flight_seeds)}, this study the {study.suite} suite at "
            f"{list(study.flight_seeds)}"
        )
    mine = study.arm(study.training(arm)).train
    theirs = next((a for a in other.arms if a.name == arm.name), None)
    if theirs is None or (theirs.fly, other.arm(other.training(theirs)).train) != (arm.fly, mine):
        raise MulvprlError(
            f"{where}: {other.name} has no arm {arm.name} with this one's train and fly overrides"
        )
    return other, other_store


# --- the trainings still mean what they meant -------------------------------------------------

# Composed by `compose` but an interpolation in a run's stored config: not a change.
RESOLVED_KEYS = ("system",)


def check_trainings(study: Study, store: Path, todo: Sequence[Step], compose: Compose) -> None:
    """Refuse a training still to run whose overrides now compose another config than its
    arm's stored runs were trained with. A study file names a training by its overrides, so a
    default changed since (an experiment's stage-I monitor, say) would change an arm between
    its seeds without a word. Compared at a stored run's seed: every value that both configs
    hold; keys added or removed since are not compared (a new option keeps the old behaviour
    by default)."""
    for key in dict.fromkeys(s.key for s in todo if isinstance(s, Training)):
        stored = sorted((store / "training" / key / "runs").glob(f"*/seed=*/{CONFIG_FILE}"))
        if not stored:
            continue
        before = OmegaConf.to_container(OmegaConf.load(stored[0]))
        overrides = study.arm(key).train
        now = compose("train", [f"seed={before['seed']}", *overrides, "report=false"])
        changed = {
            name: values
            for name, values in differences(before, OmegaConf.to_container(now)).items()
            if "<absent>" not in values and name not in RESOLVED_KEYS
        }
        if changed:
            said = "; ".join(f"{name} was {a!r}, is {b!r}" for name, (a, b) in changed.items())
            raise MulvprlError(
                f"{study.path}: arms.{key}: its train overrides {list(overrides)} now compose "
                f"another training than its stored runs were trained with "
                f"({stored[0].parents[1]}): {said}. A changed arm is a new arm: give it a new "
                "name, or pin the old values in its overrides as a new arm"
            )


# --- running it -------------------------------------------------------------------------------

Tick = Callable[[], None]
Trainer = Callable[[Training, Tick], bool]  # True: the run finished
Flyer = Callable[[Flight], str | None]  # the error that stopped it, None: flown


@dataclass(frozen=True)
class StudyPaths:
    out: Path  # run and flight folders
    store: Path  # the committed results
    doc: Path  # the experiments log's entry


@dataclass(frozen=True)
class SubprocessTrainer:
    """mulvprl-train in a subprocess with `threads` CPU threads; `tick` runs every minute, so
    that a killed session still records its wall time."""

    threads: int

    def __call__(self, job: Training, tick: Tick) -> bool:
        names = ("OMP_NUM_THREADS", "MKL_NUM_THREADS")
        env = {**os.environ, **{name: str(self.threads) for name in names}}
        process = subprocess.Popen(job.command(), env=env)
        while True:
            try:
                return process.wait(timeout=60) == 0 and job.done()
            except subprocess.TimeoutExpired:
                tick()


@dataclass(frozen=True)
class SuiteFlyer:
    """The suite flight in this process (protocol.SuiteFlight), mulvprl-fly's config composed by
    `compose` with the flight's overrides."""

    compose: Compose
    threads: int

    def __call__(self, job: Flight) -> str | None:
        run = load_run(job.run) if job.run.is_dir() else None
        if run is None or run.status != FINISHED:
            return f"{job.run}: no finished training run to fly"
        cfg = self.compose("fly", job.fly_overrides())
        # Set after composing: run folders' names hold '=' (Hydra override syntax).
        OmegaConf.update(cfg, "ckpt", str(final_checkpoint(run)))
        OmegaConf.update(cfg, "threads", self.threads)
        OmegaConf.update(cfg, "decision", job.decision)  # text: not a Hydra override
        given = command_line_keys(job.fly_overrides())
        return SuiteFlight.from_config(cfg, job.folder, given).fly()


def final_checkpoint(run: Run) -> Path:
    return Path(run.metrics["checkpoints"][run.stages[-1].name])


def run_study(
    study: Study,
    paths: StudyPaths,
    command_line: str,
    threads: int,
    trainer: Trainer,
    flyer: Flyer,
    seeds: Sequence[int] | None = None,
    compose: Compose | None = None,
) -> None:
    """Run what is not done, store the results, rewrite the study's table in its document;
    `command_line` is recorded as this session's. Failed steps are listed, then raised. With
    `compose`, a training to run must compose what its arm's stored runs trained
    (check_trainings)."""
    for previous in (paths.store / STUDY_FILE, paths.out / STUDY_FILE):
        if previous.is_file():
            check_design(study, load_study(previous))
    reuse_stored(study, paths.store, seeds)
    steps = plan_study(study, paths.out, seeds)
    todo = pending(steps, paths.store)
    if compose is not None:
        check_trainings(study, paths.store, todo, compose)
    paths.out.mkdir(parents=True, exist_ok=True)
    _copy_study(study, paths.out)
    record_path = paths.out / RECORD_FILE
    record = read_json(record_path) or {"sessions": []}
    record["study"] = study.name
    session = new_session(command_line, threads)
    # `trained` before training starts: run_provenance names the session a run finished in
    session |= {"trained": any(isinstance(s, Training) for s in todo), "flown": 0}
    record["sessions"].append(session)
    start = time.perf_counter()

    def tick() -> None:
        session["wall_s"] = time.perf_counter() - start
        write_json_atomic(record_path, record)

    tick()
    failed: list[str] = []
    for step in todo:
        if isinstance(step, Training):
            print(f"mulvprl-study: {describe(step, paths.out)}", flush=True)
            if not trainer(step, tick):
                failed.append(f"train {step.key} seed {step.seed} ({step.folder})")
        else:
            error = flyer(step)
            if error is None:
                session["flown"] += 1
                print(f"mulvprl-study: flew {step.arm} seed {step.seed} -> {step.folder}")
            else:
                failed.append(f"fly {step.arm} seed {step.seed}: {error}")
        tick()
        # stored step by step: what an interrupted session finished is in the store (and its
        # table) already
        store_study(study, paths, record)
        write_study_doc(study, paths)
    store_study(study, paths, record)
    write_study_doc(study, paths)
    print(f"mulvprl-study: stored the results in {paths.store}; wrote {paths.doc}")
    if failed:
        raise MulvprlError(f"{len(failed)} step(s) failed: " + "; ".join(failed))


def _copy_study(study: Study, folder: Path) -> None:
    dest = folder / STUDY_FILE
    if not (dest.is_file() and dest.samefile(study.path)):
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(study.path, dest)


def store_study(study: Study, paths: StudyPaths, record: dict) -> None:
    """Copy the study file, every finished run's and flight's small outputs and the record of
    sessions into the store: STORE/training/<arm>/runs/<system>/seed=<s>,
    STORE/flights/<arm>/seed=<s>."""
    store = paths.store
    _copy_study(study, store)
    runs = paths.out / "runs"
    for folder in sorted(runs.iterdir()) if runs.is_dir() else []:
        collect_runs(folder, store / "training" / folder.name, lambda r: run_provenance(r, record))
    flights = paths.out / "flights"
    flown = sorted(p.parent for p in flights.glob(f"*/seed=*/{METRICS_FILE}"))
    collect_flights(flown, flights, store)
    write_json_atomic(store / RECORD_FILE, merge_records(read_json(store / RECORD_FILE), record))


# --- the document -----------------------------------------------------------------------------


def doc_head(study: Study) -> str:
    """The head of the study's entry in the experiments log, written once: what was run, how,
    and what the arms are."""
    file = _shown(study.path)
    lines = [
        f"# Study `{study.name}`",
        "",
        f"The study file `{file}`, run (resumably: each step skips what is done) by",
        "",
        f"    mulvprl-study {file}",
        "",
        f"Its results are stored in `{STUDIES / study.name}/`; `mulvprl-results` rewrites the",
        "table below from them.",
        "",
        f"Arms (reference: {study.reference}):",
        "",
    ]
    for arm in study.arms:
        own = f"{arm.checkpoint_of}'s checkpoints" if arm.checkpoint_of else _code(arm.train)
        about = f"{arm.about} " if arm.about else ""
        lines.append(f"- **{arm.name}**: {about}(train: {own}; fly: {_code(arm.fly)})")
    return "\n".join(lines) + "\n"


def _code(overrides: Sequence[str]) -> str:
    return " ".join(f"`{o}`" for o in overrides) or "the defaults"


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def write_study_doc(study: Study, paths: StudyPaths) -> None:
    """The study's table between its markers in its document, which is created with its head
    where it does not exist."""
    name = block_name(study.name)
    if not paths.doc.is_file():
        paths.doc.parent.mkdir(parents=True, exist_ok=True)
        marked = f"{begin_marker(name)}\n{end_marker(name)}\n"
        paths.doc.write_text(doc_head(study) + "\n" + marked, encoding="utf-8")
    splice_block(paths.doc, name, study_table(paths.store))
