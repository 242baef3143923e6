"""The arms' table of a study, from its store alone (the same text on any machine).

Per arm, over its training seeds: the suite's success and that of its exploration worlds,
offices and routes, SPL, the share of flights that ended in a collision, the worst seed. Per
comparison with the reference, unit = training seed (docs: shared/EVIDENCE.md): the paired t
where the arm flies the reference's checkpoints, Welch's t otherwise (compare/flight_stats.py),
Holm-adjusted over the study's comparisons, with the minimal detectable difference.
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import yaml

from mulvprl.compare.flight_stats import SeedValues, arms_under_test, compare_procedures
from mulvprl.compare.runs import CONFIG_FILE
from mulvprl.compare.stats import SeedTest, holm
from mulvprl.compare.store import CURVES_FILE, stored_flights
from mulvprl.compare.study_file import (
    METRICS,
    RECORD_FILE,
    REUSED_FILE,
    STUDY_FILE,
    Study,
    load_study,
)
from mulvprl.compare.table7 import (
    ALPHA,
    POWER,
    SUCCESS,
    SuiteRun,
    load_suite_run,
    minimal_detectable,
    suite_success,
)
from mulvprl.errors import MulvprlError
from mulvprl.run_dir import METRICS_FILE, read_json

FALSE_ALARM = "test/coll_false_alarm_free"
FREE_VIEW = "val/coll_false_alarm_free"


@dataclass(frozen=True)
class ArmFlight:
    """One stored suite flight of an arm, and its metrics.json's SPL (None: none recorded)."""

    run: SuiteRun
    spl: float | None


def stored_arm_flights(store: Path, study: Study) -> dict[str, list[ArmFlight]]:
    """{arm: its stored suite flights, in seed order}."""
    flown: dict[str, list[ArmFlight]] = {a.name: [] for a in study.arms}
    for folder in stored_flights(store):
        arm = folder.relative_to(store / "flights").parts[0]
        if arm in flown:
            spl = (read_json(folder / METRICS_FILE) or {}).get("suite/spl")
            flown[arm].append(ArmFlight(load_suite_run(folder), spl))
    for flights in flown.values():
        flights.sort(key=lambda f: -1 if f.run.seed is None else f.run.seed)
    return flown


@dataclass(frozen=True)
class Comparison:
    """An arm against the reference in suite success, unit = training seed."""

    arm: str
    paired: bool  # it flies the reference's checkpoints
    confirmatory: bool
    test: SeedTest | None  # None: an arm has no flown training seed (in common, if paired)
    mdd: float
    holm_p: float = math.nan


def compare_arms(study: Study, flights: Mapping[str, Sequence[ArmFlight]]) -> list[Comparison]:
    """Each arm − the reference in the study's metric (the share of its flights, or of those of
    its exploration worlds, offices or routes, that succeeded) per training seed: the paired t
    on the seeds both flew where the arm flies the reference's checkpoints, else Welch's t
    (compare/flight_stats.compare_procedures); p Holm-adjusted over the study's comparisons."""
    reference = [f.run for f in flights.get(study.reference, [])]
    rows = []
    for name in study.comparisons:
        paired = study.paired(study.arm(name))
        arms = _seed_arms([f.run for f in flights.get(name, [])], reference, paired, study.metric)
        test = None if arms is None else compare_procedures(*arms, paired=paired)
        mdd = math.nan if arms is None else minimal_detectable(*arms, paired)
        rows.append(Comparison(name, paired, name in study.confirmatory, test, mdd))
    adjusted = holm([math.nan if c.test is None else c.test.p_value for c in rows])
    return [replace(c, holm_p=float(p)) for c, p in zip(rows, adjusted, strict=True)]


def _seed_arms(
    this: Sequence[SuiteRun], reference: Sequence[SuiteRun], paired: bool, metric: str
) -> tuple[SeedValues, SeedValues] | None:
    kinds, scoring = METRICS[metric]
    a = suite_success(this, kinds, scoring) if this else None
    b = suite_success(reference, kinds, scoring) if reference else None
    return arms_under_test(a, b, paired)


def _mean_sd(values: Sequence[float]) -> str:
    values = [v for v in values if v is not None and not math.isnan(v)]
    if not values:
        return "–"
    if len(values) == 1:
        return f"{values[0]:.2f}"
    return f"{statistics.mean(values):.2f} ± {statistics.stdev(values):.2f}"


def _collision_share(run: SuiteRun) -> float:
    return sum(f["outcome"] == "collision" for f in run.flights) / len(run.flights)


def false_alarms(store: Path, study: Study) -> dict[str, dict[int, float]]:
    """{arm: {training seed: test/coll_false_alarm_free}} of the checkpoints each arm flies
    (its own training's, or its lender's), from the stored training metrics."""
    found: dict[str, dict[int, float]] = {}
    for arm in study.arms:
        for path in sorted(
            (store / "training" / study.training(arm)).glob(f"runs/*/*/{METRICS_FILE}")
        ):
            metrics = read_json(path) or {}
            value, seed = metrics.get(FALSE_ALARM), metrics.get("seed")
            if isinstance(value, (int, float)) and isinstance(seed, int):
                found.setdefault(arm.name, {})[seed] = float(value)
    return found


def _worst_false_alarm(values: Mapping[int, float]) -> str:
    if not values:
        return "–"
    seed = max(sorted(values), key=lambda s: values[s])
    return f"{values[seed]:.3f} (seed {seed})"


def per_seed_table(
    study: Study, store: Path, flights: Mapping[str, Sequence[ArmFlight]]
) -> list[str]:
    """Each training seed's row: every arm's tested share and, for each distinct training, the
    false-alarm rate of its checkpoint and which validation its first stage's checkpoint is
    (kept_validation), so that a failed seed is seen beside how it was trained."""
    kinds, scoring = METRICS[study.metric]
    trainings = list(dict.fromkeys(study.training(a) for a in study.arms))
    alarms = false_alarms(store, study)
    header = ["training seed", *(a.name for a in study.arms)]
    for key in trainings:
        header += [f"{key}: free-view false alarms", f"{key}: at validation"]
        header += [f"{key}: first stage kept validation"]
    lines = [_row(header), "|--:|" + "--:|" * (len(header) - 1)]
    runs = {
        a: {f.run.seed: f.run for f in fs if f.run.seed is not None} for a, fs in flights.items()
    }
    for seed in sorted({s for seeds in runs.values() for s in seeds}):
        cells = [str(seed)]
        cells += [_shares(runs[a.name].get(seed), kinds, scoring) for a in study.arms]
        for key in trainings:
            alarm = alarms.get(key, {}).get(seed)
            trained = sorted((store / "training" / key / "runs").glob(f"*/seed={seed}"))
            cells += ["–" if alarm is None else f"{alarm:.3f}"]
            cells += [validation_alarms(trained[0]) if trained else "–"]
            cells += [kept_validation(trained[0]) if trained else "–"]
        lines.append(_row(cells))
    tested = TESTED[study.metric]
    note = (
        f"Per training seed: each arm's {tested} (the share of its flights that succeeded; in "
        "brackets, of the whole suite), and "
        "for each training its checkpoint's test/coll_false_alarm_free; the same share of the "
        "validation split's free views at the validation its last stage kept "
        "(val/coll_false_alarm_free in the stored curves; –: not stored, as for runs stored "
        "before 2026-12-25); and the validation of "
        "its first stage that the stage's checkpoint monitor kept (k of n; 'last' where the "
        "stage keeps its last epoch; ?: the monitor is not among the stored curves)."
    )
    return [*lines, "", note]


# world kinds in the order the outcomes table lists them; others follow, sorted
KIND_ORDER = ("route", "corridor", "rooms", "office", "deadend")


def outcome_table(study: Study, flights: Mapping[str, Sequence[ArmFlight]]) -> list[str]:
    """How each arm's flights ended, counted per world kind over all its training seeds: where
    its failures are (a collision with or without a recovery earlier in the flight tells a miss
    of the collision output from one of the recovery), not a test."""
    header = [
        "arm", "worlds", "flights", "succeeded", "collided, no recovery in the flight",
        "collided after a recovery", "trapped", "timed out",
    ]  # fmt: skip
    lines = [_row(header), "|---|---|" + "--:|" * (len(header) - 2)]
    for arm in study.arms:
        rows = [f for flight in flights[arm.name] for f in flight.run.flights]
        kinds = {f["kind"] for f in rows}
        for kind in [*(k for k in KIND_ORDER if k in kinds), *sorted(kinds - set(KIND_ORDER))]:
            of = [f for f in rows if f["kind"] == kind]
            crashed = [f for f in of if f["outcome"] == "collision"]
            after = sum(f.get("recoveries", 0) > 0 for f in crashed)
            counts = [
                len(of),
                sum(f["outcome"] in SUCCESS for f in of),
                len(crashed) - after,
                after,
                sum(f["outcome"] == "trapped" for f in of),
                sum(f["outcome"] == "timeout" for f in of),
            ]
            lines.append(_row([arm.name, kind, *map(str, counts)]))
    note = (
        "Outcomes: each arm's flights counted per world kind, summed over its training seeds "
        "and flight seeds (the unit is a flight: where the failures are, not a test). A "
        "collision is split by whether a recovery of the controller started earlier in the "
        "flight (flights.jsonl's recoveries): for an arm that flies with the recovery, a "
        "collision without one is a flight whose collision output never called for it."
    )
    return [*lines, "", note]


def _shares(run: SuiteRun | None, kinds: Sequence[str] | None, scoring: str | None) -> str:
    """The tested share, and the suite's in brackets where the tested share is not the suite's."""
    if run is None:
        return "–"
    tested = f"{run.share(kinds, scoring):.2f}"
    return tested if (kinds, scoring) == (None, None) else f"{tested} ({run.share():.2f})"


@dataclass(frozen=True)
class KeptValidation:
    """The validation a stored run's stage checkpoint is: the best of the stage's monitor in
    curves.csv (mode min unless the config says max), the last where the monitor is null."""

    step: int | None  # its optimiser step; None: no stages, or the monitor is not stored
    index: int  # 0-based among the stage's validations
    count: int  # the stage's validations
    last: bool  # the monitor is null: the stage keeps its last epoch
    rows: tuple[dict, ...]  # the stage's rows of curves.csv


def kept(run: Path, first: bool) -> KeptValidation:
    """KeptValidation of a stored run's first or last stage."""
    config = (
        yaml.safe_load((run / CONFIG_FILE).read_text()) if (run / CONFIG_FILE).is_file() else {}
    )
    stages = list(((config or {}).get("stages") or {}).items())
    if not stages:
        return KeptValidation(None, 0, 0, False, ())
    stage, options = stages[0 if first else -1]
    monitor, mode = (options or {}).get("monitor"), (options or {}).get("mode") or "min"
    curves = run / CURVES_FILE
    rows = list(csv.DictReader(curves.read_text().splitlines())) if curves.is_file() else []
    rows = tuple(r for r in rows if r["stage"] == stage)
    if monitor is None:
        steps = sorted({int(r["step"]) for r in rows})
        return KeptValidation(steps[-1] if steps else None, len(steps) - 1, len(steps), True, rows)
    logged = [(int(r["step"]), float(r["value"])) for r in rows if r["metric"] == monitor]
    if not logged:
        return KeptValidation(None, 0, 0, False, rows)
    pick = max if mode == "max" else min
    best = pick(range(len(logged)), key=lambda i: logged[i][1])
    return KeptValidation(logged[best][0], best, len(logged), False, rows)


def kept_validation(run: Path) -> str:
    """Which of its first stage's validations a stored run's stage checkpoint is: 'k of n',
    'last of n' where the monitor is null, '?' where the stored curves do not hold the
    monitor."""
    first = kept(run, first=True)
    if first.last:
        return f"last of {first.count}" if first.count else "last"
    return "?" if first.step is None else f"{first.index + 1} of {first.count}"


def validation_alarms(run: Path) -> str:
    """A stored run's val/coll_false_alarm_free at the validation its last stage kept; '–'
    where its curves do not hold it."""
    head = kept(run, first=False)
    rows = [r for r in head.rows if r["metric"] == FREE_VIEW and int(r["step"]) == head.step]
    return f"{float(rows[0]['value']):.3f}" if rows else "–"


def _arm_cells(arm: str, flights: Sequence[ArmFlight], alarms: Mapping[int, float]) -> list[str]:
    runs = [f.run for f in flights]
    if not runs:
        return [arm, "0", "–", *["–"] * 8, _worst_false_alarm(alarms)]
    per_seed = suite_success(runs)
    worst = int(np.argmin(per_seed.values)) if per_seed is not None else None
    return [
        arm,
        str(len(runs)),
        ", ".join("?" if r.seed is None else str(r.seed) for r in runs),
        _mean_sd([r.share() for r in runs]),
        _mean_sd([r.share(scoring="exploration") for r in runs]),
        _mean_sd([r.share(kinds=("office",)) for r in runs]),
        _mean_sd([r.share(kinds=("route",)) for r in runs]),
        _mean_sd([f.spl for f in flights]),
        _mean_sd([_collision_share(r) for r in runs]),
        "–" if worst is None else f"{per_seed.values[worst]:.2f} (seed {per_seed.seeds[worst]})",
        _worst_false_alarm(alarms),
    ]


def _comparison_cells(comparison: Comparison, reference: str) -> list[str]:
    claim = "confirmatory" if comparison.confirmatory else "exploratory"
    head = [f"{comparison.arm} − {reference}", claim]
    test = comparison.test
    mdd = "–" if math.isnan(comparison.mdd) else f"{comparison.mdd:.2f}"
    if test is None:
        return [*head, "paired t" if comparison.paired else "Welch t", *["–"] * 5]
    if math.isnan(test.p_value):  # fewer than 2 training seeds (pairs): no test
        return [*head, test.test, f"{test.estimate:+.2f}", "–", "–", test.n, mdd]
    difference = f"{test.estimate:+.2f}"
    if not math.isnan(test.low):  # an exact test has no t interval
        difference += f" [{test.low:+.2f}, {test.high:+.2f}]"
    p, adjusted = f"{test.p_value:.2g}", f"{comparison.holm_p:.2g}"
    return [*head, test.test, difference, p, adjusted, test.n, mdd]


def _row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def study_table(store: Path) -> str:
    """The arms' table and their comparisons with the reference, from the store alone (the same
    text on any machine): per arm the flown training seeds and, as mean ± sd over them, the
    suite's success, its exploration worlds', offices' and routes' success, SPL and the share
    of flights that ended in a collision, and the worst seed's suite success."""
    study = load_study(store / STUDY_FILE)
    flights = stored_arm_flights(store, study)
    hashes = sorted({f.run.suite_hash for fs in flights.values() for f in fs})
    if len(hashes) > 1:
        raise MulvprlError(f"{store}: suite runs of different suites ({', '.join(hashes)})")
    flown = sorted({f.run.seed for fs in flights.values() for f in fs if f.run.seed is not None})
    lines = [_method(study, store, hashes, flown), ""]
    header = [
        "arm", "runs", "seeds", "suite success", "exploration (rooms, offices, dead end)",
        "offices", "routes arrived", "SPL", "collisions (share of flights)",
        "worst seed: suite success", "worst seed: free-view false alarms",
    ]  # fmt: skip
    lines += [_row(header), "|---|--:|---|" + "--:|" * (len(header) - 3)]
    alarms = false_alarms(store, study)
    lines += [_row(_arm_cells(a.name, flights[a.name], alarms.get(a.name, {}))) for a in study.arms]
    header = [*COMPARISON_HEADER]
    header[3] = f"{TESTED[study.metric]} difference [95 % CI]"
    lines += ["", _row(header), "|---|---|---|--:|--:|--:|---|--:|"]
    lines += [_row(_comparison_cells(c, study.reference)) for c in compare_arms(study, flights)]
    lines += ["", *per_seed_table(study, store, flights)]
    lines += ["", *outcome_table(study, flights)]
    missing = [
        f"{a.name} seed(s) {', '.join(map(str, seeds))}"
        for a in study.arms
        if (seeds := sorted(set(study.seeds) - {f.run.seed for f in flights[a.name]}))
    ]
    note = NOTE.format(
        reference=study.reference, alpha=ALPHA, power=POWER * 100, tested=TESTED[study.metric]
    )
    lines += ["", note]
    if missing:
        lines += ["", "Not flown yet: " + "; ".join(missing) + "."]
    return "\n".join(lines) + "\n"


# what a study's metric: compares, as the table names it
TESTED = {
    "success": "suite success",
    "exploration": "exploration success",
    "offices": "office success",
    "routes": "routes arrived",
}
COMPARISON_HEADER = (
    "comparison", "claim", "test", "suite success difference [95 % CI]", "p", "p (Holm)", "n",
    f"MDD (α {ALPHA:g}, {POWER * 100:g} % power)",
)  # fmt: skip
NOTE = (
    "Per arm: mean ± sd over its training seeds of each seed's share of flights that succeeded "
    "(suite; its exploration worlds; offices; routes), its SPL (metrics.json's suite/spl) and "
    "its share of flights that ended in a collision; the worst seed's suite success, and the "
    "worst seed's test/coll_false_alarm_free (the share of long free test views its collision "
    "output calls a collision; the checkpoint the arm flies). Comparisons: each arm − "
    "{reference} in {tested}, unit = training seed (n counts training seeds, never "
    "flights): the paired t on the seeds both flew where the arm flies {reference}'s "
    "checkpoints (its checkpoint_of, or the same train overrides), Welch's t otherwise; an "
    "exact permutation or sign-flip p where the seed values have no spread (then no "
    "interval); p two-sided, Holm-adjusted over the study's comparisons; –: fewer than 2 "
    "training seeds (pairs), no test. MDD: the least true difference the row's t test detects "
    "at α {alpha:g} with {power:g} % power; a row that is not significant is inconclusive at "
    "that size, not a tie. Exploratory rows carry no verdict; a confirmatory one was declared "
    "in the study file before its runs."
)


def _method(study: Study, store: Path, hashes: Sequence[str], flown: Sequence[int]) -> str:
    record = read_json(store / RECORD_FILE) or {"sessions": []}
    trained = sorted(
        {
            str((read_json(p) or {}).get("cpu", "unknown"))
            for p in (store / "training").glob("*/runs/*/*/provenance.json")
        }
    )
    flew = sorted({str(s.get("cpu", "unknown")) for s in record["sessions"] if s.get("flown")})
    suite = f"the {study.suite} suite" + (f" (hash {hashes[0][:12]})" if hashes else "")
    threads = sorted({int(s["threads"]) for s in record["sessions"] if "threads" in s})
    return (
        f"Study `{study.name}` ({len(study.arms)} arms, reference {study.reference}) on {suite}, "
        f"flight seeds {_listed(study.flight_seeds)}; training seeds {_listed(study.seeds)} "
        f"declared; flown by at least one arm: {_listed(flown) or 'none'}. Trained on "
        f"{' / '.join(trained) or '–'}; flown on {' / '.join(flew) or '–'}."
        + (
            f" Wall time {_wall(record['sessions'])} in {len(record['sessions'])} session(s), "
            f"{_listed(threads) or '?'} thread(s) per job, one job at a time."
            if record["sessions"]
            else ""
        )
        + _reused(store)
    )


def _reused(store: Path) -> str:
    """Which arms' flights (and their training records) another study made, at which seeds."""
    taken: dict[tuple[str, str], list[int]] = {}
    for path in sorted((store / "flights").glob(f"*/seed=*/{REUSED_FILE}")):
        arm, seed = path.parent.parent.name, int(path.parent.name.removeprefix("seed="))
        study = str((read_json(path) or {}).get("study", "?"))
        taken.setdefault((arm, study), []).append(seed)
    return "".join(
        f" {arm}'s seed(s) {_listed(sorted(seeds))}: reused from study `{study}` (its record "
        f"says how they were made)."
        for (arm, study), seeds in sorted(taken.items())
    )


def _wall(sessions: Sequence[Mapping]) -> str:
    minutes = sum(float(s.get("wall_s", 0.0)) for s in sessions) / 60.0
    return f"{minutes:.0f} min" if minutes < 120 else f"{minutes / 60.0:.1f} h"


def _listed(values: Sequence[int]) -> str:
    return ", ".join(map(str, values))
