"""The Table 7 analogue: the comparison protocol's checkpoints flown on the held-out suite.

Paper Table 7 reports, per system, how far each policy flew in two real corridors before a
collision, being trapped, or the end. Here every flown checkpoint's suite run (a folder with
`manifest.json`, `flights.jsonl`, `metrics.json`, as `mulvprl-fly suite=...` writes it) gives
corridor1 and corridor2 the same way, and the suite's success rates besides, as the mean and
spread over the system's training seeds.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mulvprl.compare.stats import holm
from mulvprl.control.scores import McNemar, mcnemar_exact
from mulvprl.errors import MulvprlError

# Paper Table 7 (real corridors; Corridor 2 flown at V_max 0.3 m/s): path length, time.
PAPER_TABLE7 = {
    "dronet_sl": (("45.9 m", "229 s"), ("3.3 m", "16.3 s")),
    "deepexplorer_sil": (("7.51 m", "37.6 s"), ("3.8 m", "19.1 s")),
    "deepexplorer_mulvprl": (("27.3 m", "136 s"), ("17.1 m", "85.6 s")),
    "mulvprl": (("42.7 m", "227 s"), ("46.9 m", "177 s")),
}
CORRIDORS = ("corridor1", "corridor2")
SUCCESS = ("reached_end", "explored")
BEGIN = "<!-- table7:begin (written by mulvprl-paper --fly; edits between the markers are lost) -->"
END = "<!-- table7:end -->"


@dataclass(frozen=True)
class SuiteRun:
    """One checkpoint's flights through the suite."""

    system: str  # the flown system (with `+<coll system>_coll` when a coll_ckpt set the speed)
    seed: int | None
    suite_hash: str
    flights: tuple[dict[str, Any], ...]

    def world(self, name: str) -> list[dict[str, Any]]:
        """The flights of world `name`, one per flight seed."""
        return [f for f in self.flights if f["world"] == name]

    def share(self, kinds: Sequence[str] | None = None, scoring: str | None = None) -> float:
        rows = [
            f
            for f in self.flights
            if (kinds is None or f["kind"] in kinds)
            and (scoring is None or f["scoring"] == scoring)
        ]
        return sum(f["outcome"] in SUCCESS for f in rows) / len(rows) if rows else math.nan

    @property
    def collisions_per_km(self) -> float:
        km = sum(f["path_length_m"] for f in self.flights) / 1000.0
        return sum(f["collisions"] for f in self.flights) / km if km > 0 else math.nan


def load_suite_run(folder: Path) -> SuiteRun:
    """A suite run folder; a missing or half-written one is an error naming the file."""
    files = {name: folder / name for name in ("manifest.json", "flights.jsonl", "metrics.json")}
    for path in files.values():
        if not path.is_file():
            raise MulvprlError(f"{path}: missing (expected a finished mulvprl-fly suite= run)")
    metrics = json.loads(files["metrics.json"].read_text())
    manifest = json.loads(files["manifest.json"].read_text())
    lines = files["flights.jsonl"].read_text().splitlines()
    flights = tuple(json.loads(line) for line in lines if line.strip())
    return SuiteRun(str(metrics["system"]), metrics.get("seed"), str(manifest["hash"]), flights)


def _mean_sd(values: Sequence[float], fmt: str = "{:.2f}") -> str:
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return "–"
    if len(values) == 1:
        return fmt.format(values[0])
    return f"{fmt.format(statistics.mean(values))} ± {fmt.format(statistics.stdev(values))}"


def _corridor(runs: Sequence[SuiteRun], name: str) -> str:
    flights = [f for r in runs for f in r.world(name)]
    if not flights:
        return "–"
    reached = sum(f["outcome"] == "reached_end" for f in flights)
    path = _mean_sd([f["path_length_m"] for f in flights], "{:.1f}")
    return f"{reached}/{len(flights)}, {path} m"


def paired_outcomes(reference: Sequence[SuiteRun], other: Sequence[SuiteRun]) -> McNemar | None:
    """McNemar's exact test on the flights both systems flew: the same training seed, world and
    flight seed (None when they share none)."""

    def outcomes(runs: Sequence[SuiteRun]) -> dict[tuple, bool]:
        return {
            (r.seed, f["world"], f.get("seed")): f["outcome"] in SUCCESS
            for r in runs
            for f in r.flights
        }

    a, b = outcomes(reference), outcomes(other)
    keys = sorted(a.keys() & b.keys(), key=str)
    if not keys:
        return None
    return mcnemar_exact([a[k] for k in keys], [b[k] for k in keys])


def table7(
    runs: Sequence[SuiteRun], order: Sequence[str] = (), reference: str = "mulvprl"
) -> list[str]:
    """Markdown lines: one row per flown system, aggregated over its training seeds, with
    McNemar's paired test against `reference` (Holm-adjusted over the rows)."""
    hashes = {r.suite_hash for r in runs}
    if len(hashes) > 1:
        raise MulvprlError(f"suite runs of different suites ({', '.join(sorted(hashes))})")
    by_system: dict[str, list[SuiteRun]] = {}
    for run in runs:
        by_system.setdefault(run.system, []).append(run)
    rank = {name: i for i, name in enumerate(order)}
    names = sorted(by_system, key=lambda s: (rank.get(s.split("+")[0], len(rank)), s))
    tests = {
        name: paired_outcomes(by_system[reference], by_system[name])
        for name in names
        if name != reference and reference in by_system
    }
    tested = [name for name, test in tests.items() if test is not None]
    adjusted = dict(zip(tested, holm([tests[n].p_value for n in tested]), strict=True))
    header = [
        "system",
        "n",
        "seeds",
        "corridor1: reached, path",
        "corridor2: reached, path",
        "routes",
        "rooms, offices, dead end",
        "suite success",
        "collisions / km",
        f"paired flights: only {reference} / only this",
        "p (Holm)",
    ]
    lines = ["| " + " | ".join(header) + " |", "|---|--:|---|---|---|--:|--:|--:|--:|--:|--:|"]
    for name in names:
        group = sorted(by_system[name], key=lambda r: (r.seed is None, r.seed or 0))
        seeds = ", ".join("?" if r.seed is None else str(r.seed) for r in group)
        test = tests.get(name)
        cells = [
            name,
            str(len(group)),
            seeds,
            _corridor(group, "corridor1"),
            _corridor(group, "corridor2"),
            _mean_sd([r.share(kinds=("route",)) for r in group]),
            _mean_sd([r.share(scoring="exploration") for r in group]),
            _mean_sd([r.share() for r in group]),
            _mean_sd([r.collisions_per_km for r in group], "{:.1f}"),
            "–" if test is None else f"{test.a_only} / {test.b_only} of {test.n}",
            "–" if test is None else f"{adjusted[name]:.2g}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def paper_table7() -> list[str]:
    """The paper's Table 7 as Markdown (real corridors, for reading beside the analogue)."""
    lines = [
        "| system (paper) | Corridor 1: path, time | Corridor 2: path, time |",
        "|---|--:|--:|",
    ]
    for name, ((p1, t1), (p2, t2)) in PAPER_TABLE7.items():
        lines.append(f"| {name} | {p1}, {t1} | {p2}, {t2} |")
    return lines


def replace_between_markers(path: Path, text: str) -> None:
    """Put `text` between BEGIN and END in `path` (a hand-written doc), leaving the rest as is."""
    document = path.read_text()
    if document.count(BEGIN) != 1 or document.count(END) != 1:
        raise MulvprlError(f"{path}: expected the markers {BEGIN!r} and {END!r} once each")
    head, rest = document.split(BEGIN)
    _, tail = rest.split(END)
    path.write_text(f"{head}{BEGIN}\n{text.rstrip()}\n{END}{tail}")
