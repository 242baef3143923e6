"""mulvprl-compare DIR... : the paper-style tables of every run under run or sweep directories.

Given exactly two suite runs (mulvprl-fly suite=...) of the same suite and flight seeds, it also
prints McNemar's exact test of their paired outcomes. It takes directories, not a config, so it
is plain argparse rather than a Hydra app.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from mulvprl.apps.cli import check_writable
from mulvprl.apps.user_errors import exit_on_user_error
from mulvprl.compare import (
    DEFAULT_METRICS,
    build_comparison,
    find_runs,
    metric_key,
    write_comparison,
)
from mulvprl.control.scores import McNemar, mcnemar_exact, paired_outcomes
from mulvprl.errors import MulvprlError

SUITE_MANIFEST, SUITE_FLIGHTS = "manifest.json", "flights.jsonl"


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


def is_suite_run(path: Path) -> bool:
    return (path / SUITE_MANIFEST).is_file() and (path / SUITE_FLIGHTS).is_file()


def load_suite_run(path: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """A suite run's manifest and its flights' summaries (one JSON object per line)."""
    try:
        manifest = json.loads((path / SUITE_MANIFEST).read_text())
        lines = (path / SUITE_FLIGHTS).read_text().splitlines()
        return manifest, [json.loads(line) for line in lines if line.strip()]
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise MulvprlError(f"{path}: unreadable suite run ({error})") from None


def paired_suite_test(a: Path, b: Path) -> McNemar:
    """McNemar's exact test of two suite runs flown on the same suite worlds and flight seeds."""
    (first, rows_a), (second, rows_b) = load_suite_run(a), load_suite_run(b)
    for key in ("hash", "flight_seeds"):
        if first.get(key) != second.get(key):
            raise MulvprlError(
                f"{a} and {b}: different suite {key} ({first.get(key)} vs {second.get(key)}); "
                "a paired test needs the same worlds and flight seeds"
            )
    x, y, _ = paired_outcomes(rows_a, rows_b)
    return mcnemar_exact(x, y)


def mcnemar_line(a: Path, b: Path) -> str:
    """One line: each run's successes on the common flights, the discordant flights, p."""
    test = paired_suite_test(a, b)
    names = [load_suite_run(p)[0].get("system", str(p)) for p in (a, b)]
    return (
        f"McNemar, {test.n} paired flights: only {names[0]} ({a}) succeeded on {test.a_only}, "
        f"only {names[1]} ({b}) on {test.b_only}; exact two-sided p = {test.p_value:.4g}"
    )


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
    if len(args.dirs) == 2 and all(is_suite_run(d) for d in args.dirs):
        print(mcnemar_line(*args.dirs))
    return paths


def main(argv: list[str] | None = None) -> None:
    with exit_on_user_error():
        run(parse_args(argv))


if __name__ == "__main__":
    main()
