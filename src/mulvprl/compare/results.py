"""docs/RESULTS.md of the paper protocol: the analogues of the paper's Tables 2, 3, 4 and 6 from
the protocol's run folders (or their committed copies under results/), MulVPRL − baseline
differences tested at the unit of the claim (Welch's t on the training seeds' values, Holm's
correction; a bootstrap over seeds and test trajectories beside it as a view), per-seed
`learned`, learning curves, and the method: commands, machines, wall time, budget."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mulvprl.compare.aggregate import Group, aggregate
from mulvprl.compare.budget import job_seconds, protocol_seconds
from mulvprl.compare.claims import ClaimVerdict, check_claims, claims_table
from mulvprl.compare.frames import common_frames, frame_values, predictions_file
from mulvprl.compare.paper_values import ACC, EVA, F1, MIRROR, RMSE, paper_cell
from mulvprl.compare.runs import MIRROR_OVERRIDE, Run, find_runs, is_mirrored
from mulvprl.compare.stats import (
    UNIT,
    FrameComparison,
    Power,
    compare_frames,
    holm,
    mean,
    rmse,
    seed_power,
)
from mulvprl.compare.store import CURVES_FILE, PROVENANCE_FILE, read_curves
from mulvprl.compare.tables import format_stat
from mulvprl.run_dir import read_json
from mulvprl.tasks import COLL_KEY, STEER_KEY

# {flown system: {metric: {training seed: value}}} of the flights (Table 7's claims)
FlightValues = Mapping[str, Mapping[str, Mapping[int, float]]]
MIRROR_SYSTEMS = ("dronet_sl", "deepexplorer_sil", "deepexplorer_mulvprl", "mulvprl")
REFERENCE = "mulvprl"
FRAMES_HASH = "test/frames_hash"
# The paper's tables, in its row order.
TABLE2 = (
    "dronet_sl",
    "nvidia_cnn_sl",
    "lstm3d_sl",
    "aco_cl",
    "vivit_cl",
    "dronet_supcr",
    "deepexplorer_sil",
    "mulvprl",
)
TABLE3 = (
    "mulvprl_enc",
    "mulvprl_enc_gru",
    "mulvprl_no_cls_proj_cls_mlp",
    "mulvprl_no_cls_mlp",
    "mulvprl_no_reg_proj_reg_mlp",
    "mulvprl_no_reg_mlp",
    "mulvprl",
    "deepexplorer_sil",
    "deepexplorer_mulvprl",
)
TABLE4 = ("dronet_sl", "mulvprl")
# Issue 13: a system has learned something when its seed mean beats the trivial references.
EVA_FLOOR = 0.2
ACC_MARGIN = 0.1
ALPHA = 0.05
# Per-task comparison: metric key, per-frame metric, direction (-1: lower is better).
TASKS = {STEER_KEY: ("test/steer_rmse", rmse, -1), COLL_KEY: ("test/coll_acc", mean, 1)}
# The Table 2 columns, in order.
TABLE2_METRICS = (
    "test/steer_rmse",
    "test/steer_eva",
    "test/steer_acc_0.05",
    "test/steer_acc_0.1",
    "test/steer_acc_0.2",
    "test/coll_acc",
    "test/coll_f1",
    "test/steer_rmse_constant",
    "test/coll_acc_majority",
)
METRICS = (
    *TABLE2_METRICS,
    "test/coll_precision",
    "test/coll_recall",
    "test/frames_steer",
    "test/frames_coll",
)


@dataclass(frozen=True)
class ProtocolInfo:
    """How the results were made, for the method section."""

    command: str
    cpu: str
    wall_s: float
    sessions: int
    threads: tuple[int, ...]  # CPU threads per job of the sessions that trained
    seeds: tuple[int, ...]
    protocol: str
    # The composed protocol's frame size, batch and step budget (max_steps -1: the epochs rule).
    settings: Mapping[str, Any]
    mirror_systems: tuple[str, ...] = MIRROR_SYSTEMS
    mirror_seeds: tuple[int, ...] | None = None  # None: the seeds


@dataclass(frozen=True)
class Comparison:
    """MulVPRL against one baseline on one task: the seed-level verdict, the bootstrap view,
    what the seeds could detect, and the p after Holm over the table."""

    baseline: str
    task: str
    result: FrameComparison
    power: Power
    frames: int
    scored: int  # distinct frames any of the runs scored (> frames when their sets differ)
    p_holm: float = float("nan")


def run_problems(metrics: Mapping[str, Any]) -> list[str]:
    """What keeps one run at its trivial reference (issue 13's thresholds); [] when it learned."""
    problems = []
    eva = metrics.get("test/steer_eva")
    if isinstance(eva, (int, float)) and not eva > EVA_FLOOR:
        problems.append(f"EVA {eva:.2f} ≤ {EVA_FLOOR}")
    acc, majority = metrics.get("test/coll_acc"), metrics.get("test/coll_acc_majority")
    known = isinstance(acc, (int, float)) and isinstance(majority, (int, float))
    if known and not acc > majority + ACC_MARGIN:
        problems.append(f"coll acc {acc:.3f} ≤ majority {majority:.3f} + {ACC_MARGIN}")
    return problems


def learned(runs: Sequence[Run]) -> str:
    """Per seed: `3 of 3 seeds`, or how many learned and what kept each other seed at its
    trivial reference (a seed mean would hide a failed seed)."""
    failed = {r.seed: run_problems(r.metrics or {}) for r in runs}
    failed = {seed: why for seed, why in failed.items() if why}
    text = f"{len(runs) - len(failed)} of {len(runs)} seeds"
    if not failed:
        return text
    reasons = "; ".join(f"seed {seed}: {', '.join(why)}" for seed, why in sorted(failed.items()))
    return f"**{text}** ({reasons})"


def compare_to_reference(
    groups: Mapping[str, Group], runs: Mapping[str, Sequence[Run]], n_boot: int, seed: int = 0
) -> list[Comparison]:
    """MulVPRL − each other system on every task both have, on their common test frames: Welch's
    t on the seeds' metric values (the arms train their own seeds: independent), the bootstrap
    over seeds and test trajectories as a view; Holm's correction across these comparisons."""
    if REFERENCE not in groups:
        return []
    values = {name: [_frame_values(r) for r in runs[name]] for name in groups}
    found = []
    for name in groups:
        if name == REFERENCE or any(v is None for v in values[name] + values[REFERENCE]):
            continue
        for task, (_, metric, _) in TASKS.items():
            ours = [v[task] for v in values[REFERENCE] if task in v]
            theirs = [v[task] for v in values[name] if task in v]
            if not ours or not theirs or len(ours) < len(values[REFERENCE]):
                continue
            common = common_frames(ours, theirs)
            if common.a.shape[1] == 0:
                continue
            result = compare_frames(
                common.a, common.b, metric, common.trajectories, n_boot=n_boot, seed=seed
            )
            sd = pooled_sd(metric(common.a), metric(common.b))
            power = seed_power(min(len(common.a), len(common.b)), sd, alpha=ALPHA)
            found.append(Comparison(name, task, result, power, common.a.shape[1], common.scored))
    adjusted = holm([c.result.verdict.p_value for c in found])
    return [
        Comparison(c.baseline, c.task, c.result, c.power, c.frames, c.scored, float(p))
        for c, p in zip(found, adjusted, strict=True)
    ]


def pooled_sd(a: np.ndarray, b: np.ndarray) -> float:
    """The seed sd both arms share (root mean of their sample variances); nan below 2 seeds."""
    if min(len(a), len(b)) < 2:
        return float("nan")
    return float(np.sqrt((np.var(a, ddof=1) + np.var(b, ddof=1)) / 2))


def _frame_values(run: Run) -> dict | None:
    path = predictions_file(run)
    return frame_values(path) if path is not None and path.is_file() else None


def write_results(
    runs_root: Path,
    out: Path,
    info: ProtocolInfo,
    screen: Mapping[str, Any] | None = None,
    systems_bench: Mapping[str, Any] | None = None,
    n_boot: int = 2000,
) -> str:
    """Render RESULTS.md from the runs under `runs_root` into `out`; the text."""
    runs, _ = find_runs([runs_root]) if runs_root.is_dir() else ([], [])
    text = render_results(runs, info, screen, systems_bench, n_boot)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return text


def render_results(
    runs: Sequence[Run],
    info: ProtocolInfo,
    screen: Mapping[str, Any] | None,
    systems_bench: Mapping[str, Any] | None,
    n_boot: int,
    flight_values: FlightValues | None = None,
) -> str:
    main_runs = [r for r in runs if not is_mirrored(r)]
    main = _by_system(aggregate(main_runs, METRICS))
    mirrored = _by_system(aggregate([r for r in runs if is_mirrored(r)], METRICS))
    members = {name: [r for r in main_runs if r.path in g.paths] for name, g in main.items()}
    comparisons = compare_to_reference(main, members, n_boot)
    mirrored_runs = [r for r in runs if is_mirrored(r) and r.metrics is not None]
    verdicts = check_claims(claim_values(main_runs, mirrored_runs, flight_values or {}))
    settings = info.settings
    data = sorted({g.data for g in main.values()})
    if not data and "data" in settings:  # a protocol that has stored no run yet
        data = [str(settings["data"])]
    lines = [
        "# Results: the paper's comparison "
        + (f"on {', '.join(data)}" if data else "(no run stored yet)"),
        "",
        f"Written by `{info.command}` (mulvprl-paper, conf/protocol/{info.protocol}.yaml); rerun "
        "it to update. Every number below is the mean ± sample standard deviation (ddof = 1) "
        "over the seeds of a system (n seeds), on the test split, with p ≥ 0.5 counted as a "
        "collision. – = the system has no such output.",
        "",
        *_frames_note(main_runs),
        "## Table 2 analogue: every system",
        "",
        "`learned` counts the seeds whose run beats the trivial references (steering EVA > "
        f"{EVA_FLOOR}; collision accuracy > majority class + {ACC_MARGIN}), and names what kept "
        "each other seed there within the budget.",
        "",
        *_table2(main, members),
        "",
        "## Table 3 analogue: MulVPRL and DeepExplorer variants",
        "",
        *_table3(main, members),
        "",
        "## Table 4 analogue: EVA and F1",
        "",
        *_table4(main),
        "",
        "## MulVPRL − baseline at the unit of the claim: training seeds",
        "",
        *_differences(comparisons, main, n_boot),
        "",
        "## The paper's claims",
        "",
        *_claims(verdicts),
        "",
        "## Table 6 analogue: mirrored training data on and off",
        "",
        *_table6(main, mirrored, systems_bench),
        "",
        "## Where MulVPRL wins and where it loses",
        "",
        *_closing(comparisons, main, members),
        "",
        "## Learning curves",
        "",
        *_curves(members),
        "",
        "## Method",
        "",
        *_method(info, settings, runs),
        *_screen(screen, settings, info),
        *_failed(runs),
    ]
    return "\n".join(lines).rstrip() + "\n"


def claim_values(
    main: Sequence[Run], mirrored: Sequence[Run], flights: FlightValues
) -> dict[str, dict[str, list[float]]]:
    """{system: {metric: one value per training seed, in seed order}} for the claims: the Tables
    2–4 runs under their names, the Table 6 runs as `<system>+mirror`, the flights' seed values
    under the flown steering system's name (a `+mulvprl_coll` flight is its steering system's)."""
    values: dict[str, dict[str, list[float]]] = {}
    for suffix, runs in (("", main), (MIRROR, mirrored)):
        for run in sorted(runs, key=lambda r: (r.system, r.seed if r.seed is not None else -1)):
            for key, value in (run.metrics or {}).items():
                if key.startswith("test/") and isinstance(value, (int, float)):
                    values.setdefault(run.system + suffix, {}).setdefault(key, []).append(value)
    for system, by_metric in sorted(flights.items()):
        name = system.split("+")[0]
        for metric, by_seed in sorted(by_metric.items()):
            values.setdefault(name, {})[metric] = [by_seed[s] for s in sorted(by_seed)]
    return values


def _claims(verdicts: Sequence[ClaimVerdict]) -> list[str]:
    return [
        "Each claim the paper draws from its tables, with our verdict on the simulator: "
        "reproduced, contradicted, or inconclusive at this power (with the minimal detectable "
        "difference), and the test behind it (compare/claims.py). The four confirmatory claims "
        "were declared on 2026-12-22, before the 5-seed protocol ran, and share one Holm "
        "family; every other claim is exploratory, its p unadjusted. Flight claims use each "
        "training seed's success rate over the development suite (Table 7 analogue).",
        "",
        *claims_table(verdicts),
    ]


def _paper(table: str, system: str, metrics: Sequence[str]) -> str:
    """The paper's HDIN values of `system` on `metrics` ("–" each where it gives none)."""
    return " / ".join(paper_cell(table, system, m) for m in metrics)


def _by_system(groups: list[Group]) -> dict[str, Group]:
    """One group per system (the protocol has one setting per system); the largest wins."""
    chosen: dict[str, Group] = {}
    for g in groups:
        if g.system not in chosen or g.n > chosen[g.system].n:
            chosen[g.system] = g
    return chosen


def _ordered(groups: Mapping[str, Group], names: Sequence[str]) -> list[Group]:
    """The named systems in the paper's order, then any others present by name."""
    known = [groups[n] for n in names if n in groups]
    return known + [groups[n] for n in sorted(groups) if n not in names]


def _cell(group: Group, key: str, decimals: int = 3) -> str:
    return format_stat(group.stats.get(key), group.n, decimals)


def _frames(group: Group) -> str:
    steer, coll = group.stats.get("test/frames_steer"), group.stats.get("test/frames_coll")
    parts = [f"{s.mean:.0f}" if s else "–" for s in (steer, coll)]
    return "/".join(parts) if steer or coll else "–"


def _table2(main: Mapping[str, Group], members: Mapping[str, Sequence[Run]]) -> list[str]:
    header = ["system", "n", "steer RMSE", "EVA", "acc₀.₀₅", "acc₀.₁", "acc₀.₂", "coll acc"]
    header += ["F1", "RMSE (constant)", "acc (majority)", "test frames steer/coll", "learned"]
    header += ["paper (HDIN): RMSE / coll acc"]
    rows = [
        [
            g.system,
            str(g.n),
            *(_cell(g, k) for k in TABLE2_METRICS),
            _frames(g),
            learned(members[g.system]),
            _paper("table2", g.system, (RMSE, ACC)),
        ]
        for g in _ordered(main, TABLE2)
    ]
    return markdown_table(header, rows) if rows else ["No finished run yet."]


def _table3(main: Mapping[str, Group], members: Mapping[str, Sequence[Run]]) -> list[str]:
    header = ["system", "n", "params", "trainable (last stage)", "steer RMSE", "EVA"]
    header += ["coll acc", "F1", "learned", "paper (HDIN): RMSE / coll acc"]
    rows = [
        [
            g.system,
            str(g.n),
            _count(g.params),
            _count(g.trainable),
            *(_cell(g, k) for k in ("test/steer_rmse", "test/steer_eva", "test/coll_acc")),
            _cell(g, "test/coll_f1"),
            learned(members[g.system]),
            _paper("table3", g.system, (RMSE, ACC)),
        ]
        for g in (main[n] for n in TABLE3 if n in main)
    ]
    return markdown_table(header, rows) if rows else ["No finished run of these systems yet."]


def _count(values: tuple[int, ...]) -> str:
    """An exact parameter count (the paper's style, 321,634); a range where seeds disagree."""
    return "–" if not values else "–".join(f"{v:,}" for v in sorted({values[0], values[-1]}))


def _table4(main: Mapping[str, Group]) -> list[str]:
    header = ["system", "n", "EVA", "coll acc", "precision", "recall", "F1"]
    header += ["paper (HDIN): EVA / F1"]
    keys = ("test/steer_eva", "test/coll_acc", "test/coll_precision", "test/coll_recall")
    rows = [
        [
            g.system,
            str(g.n),
            *(_cell(g, k) for k in keys),
            _cell(g, "test/coll_f1"),
            _paper("table4", g.system, (EVA, F1)),
        ]
        for g in (main[n] for n in TABLE4 if n in main)
    ]
    return markdown_table(header, rows) if rows else ["No finished run of these systems yet."]


def _differences(
    comparisons: Sequence[Comparison], main: Mapping[str, Group], n_boot: int
) -> list[str]:
    lines = [
        "Per baseline and task: MulVPRL's seed-mean metric minus the baseline's (steering RMSE: "
        "negative = MulVPRL better; collision accuracy: positive = MulVPRL better), on the test "
        "frames both scored. The unit is the training seed: each seed's run gives one value, "
        "and the verdict is Welch's t on those values (each system trains its own seeds, so "
        "the arms are independent), with its 95 % t interval; p (Holm): adjusted over all the "
        f"comparisons of this table (family-wise α = {ALPHA}). These comparisons are "
        "exploratory; the confirmatory claims, declared before the runs, are in the claims "
        "table below. MDD: the minimal detectable difference of this design (Welch, α "
        f"{ALPHA}, 80 % power, the pooled seed sd). Bootstrap: {n_boot} replicates drawing the "
        "test trajectories (shared by both arms), then each arm's seeds: a view of the same "
        "difference, not a verdict.",
        "",
    ]
    if not comparisons:
        missing = REFERENCE not in main
        why = "no finished MulVPRL run" if missing else "no per-frame predictions to compare"
        return [*lines, f"None yet ({why})."]
    header = ["baseline", "metric", "MulVPRL", "baseline value", "n", "difference"]
    header += ["95 % interval (t)", "p (Welch)", "p (Holm)", "MDD", "bootstrap view"]
    header += ["verdict", "frames"]
    rows = []
    for c in comparisons:
        key, _, direction = TASKS[c.task]
        v, view = c.result.verdict, c.result.view
        frames = str(c.frames) if c.frames == c.scored else f"{c.frames} of {c.scored}"
        boot = (
            "–" if view is None else f"[{view.low:+.4f}, {view.high:+.4f}], {view.clusters} traj."
        )
        rows.append(
            [
                c.baseline,
                "steer RMSE" if c.task == STEER_KEY else "coll acc",
                _cell(main[REFERENCE], key),
                _cell(main[c.baseline], key),
                f"{v.n_a} + {v.n_b}",
                f"{v.estimate:+.4f}",
                _interval(v.low, v.high),
                _p(v.p_value),
                _p(c.p_holm),
                _number(c.power.mdd),
                boot,
                _verdict(c, direction),
                frames,
            ]
        )
    notes = sorted(
        {
            f"{c.baseline} ({_task(c.task)}): {n}"
            for c in comparisons
            for n in c.result.verdict.notes
        }
    )
    tail = ["", "Notes on the seeds:", *(f"- {n}" for n in notes)] if notes else []
    return [*lines, *markdown_table(header, rows), *tail]


def _task(task: str) -> str:
    return "RMSE" if task == STEER_KEY else "coll acc"


def _interval(low: float, high: float) -> str:
    return "–" if np.isnan(low) else f"[{low:+.4f}, {high:+.4f}]"


def _p(p: float) -> str:
    return "–" if np.isnan(p) else f"{p:.4f}"


def _number(x: float) -> str:
    return "–" if not np.isfinite(x) else f"{x:.4f}"


def _verdict(c: Comparison, direction: int) -> str:
    if np.isnan(c.p_holm):
        return "not tested"
    if not c.p_holm < ALPHA:
        return "no significant difference"
    return "MulVPRL better" if direction * c.result.verdict.estimate > 0 else "MulVPRL worse"


def _table6(
    main: Mapping[str, Group], mirrored: Mapping[str, Group], bench: Mapping[str, Any] | None
) -> list[str]:
    speed = {r["system"]: r for r in (bench or {}).get("rows", [])}
    size = (bench or {}).get("input", ["?", "?"])
    header = ["system", "mirroring", "n", "steer RMSE", "EVA", "coll acc", "model bytes (fp32)"]
    header += ["frames/s", "paper (HDIN, mirrored): RMSE / coll acc"]
    rows = []
    for name in MIRROR_SYSTEMS:
        bench_row = speed.get(name)
        fps = "–"
        model_bytes = "–"
        if bench_row:
            key = "streaming_fps" if bench_row.get("streams") else "reencode_fps"
            fps = f"{bench_row[key]:.1f}"
            model_bytes = f"{bench_row['fp32_bytes']:,}"
        for label, groups in (("off", main), ("on", mirrored)):
            g = groups.get(name)
            keys = ("test/steer_rmse", "test/steer_eva", "test/coll_acc")
            cells = [_cell(g, k) for k in keys] if g else ["not run", "–", "–"]
            paper = _paper("table6", name + MIRROR, (RMSE, ACC)) if label == "on" else ""
            rows.append([name, label, str(g.n if g else 0), *cells, model_bytes, fps, paper])
    note = (
        f"Model bytes and frames/s: bench/bench_systems.py (bench/results/systems.json), fp32 "
        f"PyTorch on one thread at {size[1]}×{size[0]} with random weights, streaming policy "
        "where the system streams; the size and speed do not depend on the weights."
    )
    return [*markdown_table(header, rows), "", note if bench else "No streaming benchmark found."]


def _closing(
    comparisons: Sequence[Comparison],
    main: Mapping[str, Group],
    members: Mapping[str, Sequence[Run]],
) -> list[str]:
    if not comparisons:
        return ["Not enough finished runs to say yet."]
    lines = []
    for verdict in ("MulVPRL better", "MulVPRL worse", "no significant difference"):
        hits = [
            f"{c.baseline} ({_task(c.task)})"
            for c in comparisons
            if _verdict(c, TASKS[c.task][2]) == verdict
        ]
        lines.append(
            f"- {verdict} (Welch on {UNIT}, Holm, α = {ALPHA}): " + (", ".join(hits) or "none")
        )
    for task, (key, _, direction) in TASKS.items():
        ranked = sorted(
            (g for g in main.values() if key in g.stats),
            key=lambda g: -direction * g.stats[key].mean,
        )
        names = [g.system for g in ranked]
        if REFERENCE in names:
            lines.append(
                f"- MulVPRL ranks {names.index(REFERENCE) + 1} of {len(names)} on seed-mean "
                f"{_task(task)} (best first: {', '.join(names[:3])})."
            )
    failed = []
    for name in sorted(main):
        learnt = sum(not run_problems(r.metrics or {}) for r in members[name])
        if learnt < len(members[name]):
            failed.append(f"{name} ({learnt} of {len(members[name])} seeds learned)")
    lines.append(
        "- Seeds at or below the trivial reference within the budget: "
        + (", ".join(failed) or "none")
    )
    return lines


def _curves(members: Mapping[str, Sequence[Run]]) -> list[str]:
    """Validation loss against step per system and stage, mean over the seeds that logged it,
    and the change over the last half of the budget (a falling curve had not converged)."""
    header = ["system", "stage", "metric", "seeds", "val loss at step (mean over seeds)"]
    header += ["change over the last half"]
    rows = []
    for name in sorted(members):
        curves: dict[tuple[str, str], dict[int, list[float]]] = {}
        seeds: dict[tuple[str, str], set] = {}
        for run in members[name]:
            for stage, step, metric, value in read_curves(run.path / CURVES_FILE):
                if not metric.endswith("loss"):  # the free-view alarms: the study tables'
                    continue
                curves.setdefault((stage, metric), {}).setdefault(step, []).append(value)
                seeds.setdefault((stage, metric), set()).add(run.seed)
        for (stage, metric), by_step in curves.items():
            steps = sorted(by_step)
            means = [float(np.mean(by_step[t])) for t in steps]
            points = " → ".join(f"{t}: {m:.3g}" for t, m in zip(steps, means, strict=True))
            half = next(i for i, t in enumerate(steps) if t >= steps[-1] / 2)
            change = (means[-1] - means[half]) / abs(means[half]) if means[half] else float("nan")
            rows.append(
                [name, stage, metric, str(len(seeds[(stage, metric)])), points, f"{change:+.1%}"]
            )
    if not rows:
        return ["No stored learning curves (curves.csv) yet."]
    return [
        "Each stage's validation losses as its CSV log recorded them (one validation per epoch), "
        "averaged over the seeds at each step; the last column is the relative change from the "
        "first validation at or after half the budget to the last one (a value far below 0: the "
        "stage was still learning when the budget ended).",
        "",
        *markdown_table(header, rows),
    ]


def _method(info: ProtocolInfo, settings: Mapping[str, Any], runs: Sequence[Run]) -> list[str]:
    finished = [r for r in runs if r.metrics is not None]
    hours = info.wall_s / 3600
    threads = " or ".join(map(str, info.threads)) or "?"
    steps = settings.get("max_steps")
    budget = (
        f"{steps} optimiser steps in every stage of every system"
        if isinstance(steps, int) and steps > 0
        else "the paper's epochs per system and stage (Table 1, conf/hparams)"
    )
    not_run = (
        ["- **Not run yet**: `make paper` fills the tables (estimate below)."]
        if not finished
        else []
    )
    seeds = sorted({r.seed for r in finished if r.seed is not None})
    return [
        *not_run,
        f"- Command: `{info.command}`; {len(finished)} finished runs, seeds "
        f"{', '.join(map(str, seeds)) or '–'}.",
        f"- Budget: {budget}; frames {settings.get('width')}×{settings.get('height')}, batch "
        f"{settings.get('batch_size')}; one job at a time, {threads} threads each "
        "(OMP_NUM_THREADS). The two-stage systems' heads train the same number of steps on "
        "cached frozen features. Tables 2–4 train without mirroring; Table 6's `on` rows add "
        f"`{MIRROR_OVERRIDE}`.",
        *_machines(finished, info),
        f"- Wall time: {info.wall_s:.0f} s ({hours:.2f} h) over {info.sessions} session(s) of "
        "the command (training, prediction pass, this file; not the flights).",
        "- Flights of these checkpoints in the simulator: docs/experiments/table7-analogue.md "
        "(Table 7 analogue).",
        "- Per-run W&B logs (`logger=many` is the protocol's; offline without credentials): "
        "grouped per system, tagged with the dataset, `seed=N` and `protocol=NAME`; "
        "`wandb sync outputs/paper/<data>/runs/*/*/*/wandb/offline-run-*` uploads them, and a "
        "W&B table grouped by system and filtered on the `protocol` tag and the final stage's "
        "job type gives Table 2.",
        "",
    ]


def _machines(runs: Sequence[Run], info: ProtocolInfo) -> list[str]:
    """Which CPU, torch and commit trained each seed's runs (their provenance.json; the
    session's CPU for runs stored without one)."""
    by_seed: dict[int | None, set[str]] = {}
    for run in runs:
        origin = read_json(run.path / PROVENANCE_FILE) or {}
        cpu = str(origin.get("cpu", info.cpu))
        torch_version = str(origin.get("torch", "?"))
        commit = str(origin.get("commit", "?"))[:8] + (" (dirty)" if origin.get("dirty") else "")
        by_seed.setdefault(run.seed, set()).add(f"{cpu}, torch {torch_version}, commit {commit}")
    if not by_seed:
        return [f"- Machine: {info.cpu}."]
    return [
        "- Machines (all systems of a seed trained in one go on one machine): "
        + "; ".join(
            f"seed {seed}: {' / '.join(sorted(where))}"
            for seed, where in sorted(by_seed.items(), key=lambda kv: (kv[0] is None, kv[0] or 0))
        )
        + "."
    ]


def _screen(
    screen: Mapping[str, Any] | None, settings: Mapping[str, Any], info: ProtocolInfo
) -> list[str]:
    steps = settings.get("max_steps")
    if not screen or not isinstance(steps, int) or steps <= 0:
        return []
    rows = screen["rows"]
    overhead = float(screen.get("overhead_s", 0.0))
    header = ["system", "stages", "s / step", "s / eval batch", "train/val/test batches"]
    header += [f"est. s per run at {steps} steps"]
    table = [
        [
            r["system"],
            str(len(r["stages"])),
            f"{r['train_step_s']:.3f}",
            f"{r['eval_batch_s']:.3f}",
            f"{r['train_batches']}/{r['val_batches']}/{r['test_batches']}",
            f"{job_seconds(r, steps, overhead):.0f}",
        ]
        for r in rows
    ]
    mirror_seeds = len(info.seeds if info.mirror_seeds is None else info.mirror_seeds)
    total = protocol_seconds(
        rows, steps, len(info.seeds), info.mirror_systems, mirror_seeds, overhead
    )
    check = screen.get("check")
    checked = []
    if check:
        estimate = sum(
            job_seconds(r, check["steps"], overhead) for r in rows if r["system"] in check["jobs"]
        )
        jobs = ", ".join(f"{name} {seconds:.0f} s" for name, seconds in check["jobs"].items())
        checked = [
            f"**Check against real runs** at {check['steps']} steps (`{check['command']}`): "
            f"{jobs} = {sum(check['jobs'].values()):.0f} s, against {estimate:.0f} s "
            f"estimated from this screen ({check['note']}). Rerun the screen and this check on "
            "a quiet machine before relying on the estimate.",
            "",
        ]
    return [
        "### Throughput screen and budget",
        "",
        f"`{screen['command']}` on {screen['cpu']}, {screen['threads']} threads, median of "
        f"{screen['steps']} steps after {screen['warmup']} warm-up steps "
        "(bench/results/protocol.json). The estimate adds a validation pass per epoch, the "
        "test and prediction passes, the two-stage systems' feature pass and "
        f"{overhead:.0f} s of start-up per run (compare/budget.py).",
        "",
        *markdown_table(header, table),
        "",
        f"Estimated protocol time at {steps} steps ({len(info.seeds)} seeds; Table 6: "
        f"{len(info.mirror_systems)} systems × {mirror_seeds} seeds): {total:.0f} s = "
        f"{total / 3600:.2f} h.",
        "",
        *checked,
    ]


def _failed(runs: Sequence[Run]) -> list[str]:
    failed = [r for r in runs if r.metrics is None]
    if not failed:
        return []
    rows = [
        [str(r.path), r.system, "–" if r.seed is None else str(r.seed), r.describe_problem()]
        for r in failed
    ]
    return [
        f"## Runs without results ({len(failed)})",
        "",
        "Rerunning the command resumes them.",
        "",
        *markdown_table(["path", "system", "seed", "problem and progress"], rows),
    ]


def _frames_note(runs: Sequence[Run]) -> list[str]:
    """Warn when the runs were not all scored on one recorded set of test frames."""
    hashes: dict[str, set[str]] = {}
    for run in runs:
        if run.metrics is not None:
            value = run.metrics.get(FRAMES_HASH)
            key = value if isinstance(value, str) and value else "unrecorded"
            hashes.setdefault(key, set()).add(run.system)
    if len(hashes) <= 1 and "unrecorded" not in hashes:
        return []
    sets = "; ".join(
        f"{h if h == 'unrecorded' else h[:8]}: {', '.join(sorted(n))}"
        for h, n in sorted(hashes.items())
    )
    return [
        "> **Warning:** the runs were not all scored on one recorded set of test frames "
        f"(`{FRAMES_HASH}`; {sets}). Each MulVPRL − baseline comparison below uses the frames "
        "both systems scored.",
        "",
    ]


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    text = ("mirroring", "verdict", "learned", "system", "problem and progress")
    align = ["---" if i == 0 or h in text else "--:" for i, h in enumerate(header)]
    return [line(header), "|" + "|".join(align) + "|", *(line(r) for r in rows)]
