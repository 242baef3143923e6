"""mulvprl-compare DIR... : the paper-style tables of every run under run or sweep directories.

It takes directories, not a config, so it is plain argparse rather than a Hydra app.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mulvprl.apps.cli import check_writable
from mulvprl.compare import (
    DEFAULT_METRICS,
    build_comparison,
    find_runs,
    metric_key,
    write_comparison,
)
from mulvprl.errors import MulvprlError, exit_on_user_error


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="mulvprl-compare",
        description="Average the test metrics of training runs over seeds per system and dataset; "
        "write comparison.md, comparison.csv and comparison.html.",
    )
    parser.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="run or sweep directory")
    parser.add_argument("--out", type=Path, help="output folder (default: the first DIR)")
    parser.add_argument(
        "--metrics",
        nargs="+",
        default=list(DEFAULT_METRICS),
        metavar="KEY",
        help="metrics.json keys to tabulate, in order, with or without the test/ prefix "
        "(default: %(default)s)",
    )
    return parser.parse_args(argv)


def run(args: argparse.Namespace) -> list[Path]:
    """Find, aggregate and write; warn on stderr about every run that has no results."""
    if args.out:
        check_writable(args.out, "--out")
    runs, skipped = find_runs(args.dirs)
    if not runs:
        where = ", ".join(map(str, args.dirs))
        raise MulvprlError(
            f"{where}: no training run found (expected folders with .hydra/config.yaml)"
        )
    for path in skipped:
        print(
            f"note: {path}: Hydra folder without `system` in its config, not a training run",
            file=sys.stderr,
        )
    comparison = build_comparison(runs, args.dirs, [metric_key(m) for m in args.metrics])
    for failed in comparison.failed:
        print(
            f"warning: {failed.path} ({failed.system}, {failed.data}, seed {failed.seed}): "
            f"{failed.describe_problem()}",
            file=sys.stderr,
        )
    for line in comparison.frame_set_warnings():
        print(f"warning: {line}", file=sys.stderr)
    paths = write_comparison(comparison, args.out or args.dirs[0])
    finished = sum(g.n for g in comparison.groups)
    groups, failed = len(comparison.groups), len(comparison.failed)
    print(f"{finished} finished runs in {groups} groups, {failed} without results")
    for path in paths:
        print(f"wrote {path}")
    return paths


def main(argv: list[str] | None = None) -> None:
    with exit_on_user_error():
        run(parse_args(argv))


if __name__ == "__main__":
    main()
