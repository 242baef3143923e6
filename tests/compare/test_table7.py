"""The Table 7 analogue: suite runs aggregated per system over training seeds, written into a
hand-written document between its markers."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mulvprl.compare.table7 import (
    BEGIN,
    END,
    SuiteRun,
    load_suite_run,
    paired_outcomes,
    paper_table7,
    replace_between_markers,
    table7,
)
from mulvprl.errors import MulvprlError


def flight(world: str, kind: str, outcome: str, path: float, collisions: int = 0) -> dict:
    scoring = "arrival" if kind in ("route", "corridor") else "exploration"
    return {
        "world": world,
        "kind": kind,
        "scoring": scoring,
        "outcome": outcome,
        "path_length_m": path,
        "collisions": collisions,
    }


def suite_run(folder: Path, system: str, seed: int, flights: list[dict], suite: str = "h1") -> Path:
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text(json.dumps({"hash": suite}))
    (folder / "flights.jsonl").write_text("".join(json.dumps(f) + "\n" for f in flights))
    (folder / "metrics.json").write_text(json.dumps({"system": system, "seed": seed}))
    return folder


def test_rows_aggregate_each_system_over_its_training_seeds(tmp_path: Path) -> None:
    good = [
        flight("corridor1", "corridor", "reached_end", 46.0),
        flight("corridor2", "corridor", "reached_end", 47.0),
        flight("route00", "route", "reached_end", 30.0),
        flight("route01", "route", "trapped", 10.0),
        flight("office00", "office", "explored", 20.0),
    ]
    bad = [
        flight("corridor1", "corridor", "trapped", 12.0),
        flight("corridor2", "corridor", "collision", 4.0, collisions=1),
        flight("route00", "route", "trapped", 1.0),
        flight("route01", "route", "trapped", 2.0),
        flight("office00", "office", "collision", 1.0, collisions=1),
    ]
    runs = [
        load_suite_run(suite_run(tmp_path / "a0", "mulvprl", 0, good)),
        load_suite_run(suite_run(tmp_path / "a1", "mulvprl", 1, bad)),
        load_suite_run(suite_run(tmp_path / "b0", "dronet_sl", 0, good)),
    ]
    lines = table7(runs, order=["dronet_sl", "mulvprl"])
    assert lines[2].startswith("| dronet_sl | 1 | 0 | 1/1, 46.0 m | 1/1, 47.0 m | 0.50 |")
    mulvprl = lines[3].split(" | ")
    assert mulvprl[:3] == ["| mulvprl", "2", "0, 1"]
    assert mulvprl[3] == "1/2, 29.0 ± 24.0 m"  # corridor1: 46 and 12 m
    assert mulvprl[4] == "1/2, 25.5 ± 30.4 m"
    assert mulvprl[5] == "0.25 ± 0.35"  # routes: 1/2 and 0/2
    assert mulvprl[6] == "0.50 ± 0.71"  # the office: explored, then a collision
    assert mulvprl[7] == "0.40 ± 0.57"  # 4/5 and 0/5 of the flights
    # collisions per km: none in 153 m, then 2 in 20 m
    assert mulvprl[8].rstrip(" |") == "50.0 ± 70.7"


def test_paired_column_pairs_flights_by_training_seed_world_and_flight_seed(
    tmp_path: Path,
) -> None:
    def run(name: str, system: str, seed: int, outcomes: list[str]) -> SuiteRun:
        flights = [
            {**flight(f"route{i:02d}", "route", outcome, 10.0), "seed": 0}
            for i, outcome in enumerate(outcomes)
        ]
        return load_suite_run(suite_run(tmp_path / name, system, seed, flights))

    ok, no = "reached_end", "trapped"
    runs = [
        run("m0", "mulvprl", 0, [ok, ok, ok, no]),
        run("m1", "mulvprl", 1, [ok, no, no, no]),
        run("d0", "dronet_sl", 0, [no, no, ok, ok]),  # only mulvprl: route00, route01
        run("d1", "dronet_sl", 1, [no, no, no, no]),  # only mulvprl: route00
        run("e2", "aco_cl", 2, [ok, ok, ok, ok]),  # no training seed in common with mulvprl
    ]
    rows = {line.split(" | ")[0][2:]: line.split(" | ") for line in table7(runs)[2:]}
    assert rows["dronet_sl"][9:] == ["3 / 1 of 8", "0.62 |"]  # exact: 2 * 5/16
    assert rows["aco_cl"][9:] == ["–", "– |"] and rows["mulvprl"][9:] == ["–", "– |"]
    assert paired_outcomes(runs[:2], runs[4:]) is None


def test_runs_of_two_suites_are_refused_and_a_half_written_run_is_named(tmp_path: Path) -> None:
    one = [flight("route00", "route", "reached_end", 30.0)]
    a = load_suite_run(suite_run(tmp_path / "a", "mulvprl", 0, one, suite="h1"))
    b = load_suite_run(suite_run(tmp_path / "b", "mulvprl", 1, one, suite="h2"))
    with pytest.raises(MulvprlError, match="different suites"):
        table7([a, b])
    (tmp_path / "a" / "metrics.json").unlink()
    with pytest.raises(MulvprlError, match=r"a/metrics.json: missing"):
        load_suite_run(tmp_path / "a")


def test_the_marked_section_is_replaced_and_the_rest_kept(tmp_path: Path) -> None:
    doc = tmp_path / "flight.md"
    doc.write_text(f"# Title\n\nbefore\n{BEGIN}\nold table\n{END}\nafter\n")
    replace_between_markers(doc, "| new |\n")
    replace_between_markers(doc, "| newer |\n")  # idempotent on its own output
    assert doc.read_text() == f"# Title\n\nbefore\n{BEGIN}\n| newer |\n{END}\nafter\n"
    doc.write_text("no markers\n")
    with pytest.raises(MulvprlError, match="expected the markers"):
        replace_between_markers(doc, "x")


def test_the_paper_rows_are_the_papers_table7() -> None:
    text = "\n".join(paper_table7())
    assert "| mulvprl | 42.7 m, 227 s | 46.9 m, 177 s |" in text
    assert "| dronet_sl | 45.9 m, 229 s | 3.3 m, 16.3 s |" in text
