"""mulvprl-study: an arm comparison in one resumable command (compare/study.py).

    mulvprl-study conf/study/explore_screen.yaml [--seeds 0 1] [--threads N] [--dry-run]

Trains each distinct training of the study file's arms at each seed (a mulvprl-train
subprocess), flies each arm through the study's suite, stores the results (results/studies/NAME
in a checkout, i.e. where results/ exists; OUT/results otherwise) and writes the arms' table into
docs/experiments/NAME.md (OUT/NAME.md outside a checkout). Rerunning it continues where it
stopped. Plain argparse: the study file is the configuration.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from mulvprl.apps.user_errors import exit_on_user_error
from mulvprl.compare.store import RESULTS_DIR
from mulvprl.compare.study import (
    Flight,
    StudyPaths,
    SubprocessTrainer,
    SuiteFlyer,
    describe,
    pending,
    plan_study,
    reusable,
    run_study,
    stored_flight,
)
from mulvprl.compare.study_file import DOCS, STUDIES, load_study
from mulvprl.conf import compose


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="mulvprl-study",
        description="Train and fly every arm of a study file at every seed, resumably; store the "
        "results and write the arms' table.",
    )
    parser.add_argument("study", type=Path, help="the study file, e.g. conf/study/NAME.yaml")
    parser.add_argument(
        "--seeds", nargs="+", type=int, metavar="SEED", help="default: the study file's seeds"
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=os.cpu_count() or 1,
        help="CPU threads of each training and flight, one at a time (default: all cores)",
    )
    parser.add_argument("--out", type=Path, help="run folders (default: outputs/studies/NAME)")
    parser.add_argument(
        "--store",
        type=Path,
        help=f"the stored results (default: {STUDIES}/NAME in a checkout, OUT/results otherwise)",
    )
    parser.add_argument("--dry-run", action="store_true", help="print the plan, run nothing")
    return parser.parse_args(argv)


def paths_of(args: argparse.Namespace, name: str) -> StudyPaths:
    out = (args.out or Path("outputs") / "studies" / name).resolve()
    checkout = (Path.cwd() / RESULTS_DIR).is_dir()
    store = args.store or (Path.cwd() / STUDIES / name if checkout else out / "results")
    doc = (
        Path.cwd() / DOCS / f"{name}.md" if checkout and args.store is None else out / f"{name}.md"
    )
    return StudyPaths(out, store.resolve(), doc)


def run(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    study = load_study(args.study)
    paths = paths_of(args, study.name)
    if args.dry_run:
        steps = plan_study(study, paths.out, args.seeds)
        reused = reusable(study, paths.store, args.seeds)
        todo = pending(steps, paths.store, reused)
        for step in steps:
            if step in todo:
                state = "to do  "
            elif isinstance(step, Flight):
                state = "reuse  " if stored_flight(step, paths.store) in reused else "done   "
            else:
                state = "done   " if step.done() else "no need"
            print(f"{state} {describe(step, paths.out)}")
        return
    command_line = " ".join(["mulvprl-study", *(argv if argv is not None else sys.argv[1:])])
    trainer, flyer = SubprocessTrainer(args.threads), SuiteFlyer(compose, args.threads)
    run_study(study, paths, command_line, args.threads, trainer, flyer, args.seeds, compose=compose)


def main(argv: list[str] | None = None) -> None:
    with exit_on_user_error():
        run(argv)


if __name__ == "__main__":
    main()
