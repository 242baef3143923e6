"""The committed results: a run's small outputs copied into the store (and nothing it does not
need), its provenance kept until it is retrained, and every generated document rebuilt from the
store alone — `check` fails with a diff where a document and the store disagree."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_compare_results import INFO, PREDICTIONS, protocol_runs

from mulvprl.apps.results import run as results_app
from mulvprl.compare.documents import (
    BLOCKS,
    begin_marker,
    check_documents,
    end_marker,
    load_store,
    write_documents,
)
from mulvprl.compare.results import write_results
from mulvprl.compare.store import (
    CURVES_FILE,
    PROVENANCE_FILE,
    collect_flights,
    collect_runs,
    read_curves,
    store_bytes,
    store_dir,
)
from mulvprl.errors import MulvprlError

# val/coll_acc is not kept, val/coll_false_alarm_free is
CURVE_LOG = (
    "epoch,step,train/loss,val/loss,val/coll_acc,val/coll_false_alarm_free\n"
    "0,9,1.0,,,\n0,86,,0.90,0.8,0.25\n1,172,,0.70,0.9,0.0\n"
)


def provenance(cpu: str):
    return lambda run: {"cpu": cpu, "torch": "2.13.0+cpu", "commit": "abc12345", "dirty": False}


def fake_protocol(root: Path) -> Path:
    """protocol_runs with a CSV log in every finished stage."""
    runs = protocol_runs(root)
    for log_dir in runs.glob("*/sim/*/*/"):
        if (log_dir / "done.json").is_file():
            (log_dir / "csv").mkdir()
            (log_dir / "csv" / "metrics.csv").write_text(CURVE_LOG)
    return runs


def suite_run(folder: Path, system: str, seed: int, successes: int) -> Path:
    flights = [
        {"world": f"w{i}", "kind": "route", "scoring": "arrival", "path_length_m": 10.0,
         "collisions": 0, "outcome": "reached_end" if i < successes else "collided"}
        for i in range(4)
    ]  # fmt: skip
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text(json.dumps({"hash": "h1"}))
    (folder / "flights.jsonl").write_text("".join(json.dumps(f) + "\n" for f in flights))
    (folder / "metrics.json").write_text(json.dumps({"system": system, "seed": seed}))
    return folder


def test_collect_keeps_the_small_outputs_and_reads_back_as_runs(tmp_path: Path) -> None:
    runs = fake_protocol(tmp_path / "runs")
    store = tmp_path / "store"
    stored = collect_runs(runs, store, provenance("CPU A"))
    # 9 Tables 2-4 runs and the mirrored one; the unfinished aco_cl run is not stored
    assert len(stored) == 10 and not (store / "runs" / "aco_cl").exists()
    one = store / "runs" / "mulvprl" / "seed=1"
    files = sorted(str(p.relative_to(one)) for p in one.rglob("*") if p.is_file())
    assert files == sorted(
        [".hydra/config.yaml", ".hydra/hydra.yaml", ".hydra/overrides.yaml", "metrics.json",
         str(PREDICTIONS), CURVES_FILE, PROVENANCE_FILE]
    )  # fmt: skip
    assert (store / "runs" / "mulvprl" / "mirrored,seed=0" / "metrics.json").is_file()
    assert read_curves(one / CURVES_FILE) == [
        (stage, step, metric, value)
        for stage in ("contrastive", "head")
        for step, loss, alarms in ((86, 0.9, 0.25), (172, 0.7, 0.0))
        for metric, value in (("val/loss", loss), ("val/coll_false_alarm_free", alarms))
    ]
    # the store reads as the runs did: the same tables, learned and differences
    from_runs = write_results(runs, tmp_path / "a.md", INFO, n_boot=200)
    from_store = write_results(store / "runs", tmp_path / "b.md", INFO, n_boot=200)
    assert from_store.split("## Learning curves")[0] == from_runs.split("## Learning curves")[0]
    assert "val/coll_false_alarm_free" not in from_store.split("## Learning curves")[1]
    assert "seed 1: CPU A, torch 2.13.0+cpu, commit abc12345" in from_store
    assert 0 < store_bytes(store) < 200_000


def test_provenance_stays_until_the_run_is_trained_again(tmp_path: Path) -> None:
    runs = fake_protocol(tmp_path / "runs")
    store = tmp_path / "store"
    collect_runs(runs, store, provenance("CPU A"))
    collect_runs(runs, store, provenance("CPU B"))  # the same runs, collected on another machine
    stored = store / "runs" / "dronet_sl" / "seed=0" / PROVENANCE_FILE
    assert json.loads(stored.read_text())["cpu"] == "CPU A"
    metrics = runs / "dronet_sl" / "sim" / "protocol=sim,seed=0" / "metrics.json"
    metrics.write_text(metrics.read_text().replace('"seed": 0', '"seed": 0, "retrained": 1'))
    collect_runs(runs, store, provenance("CPU B"))
    assert json.loads(stored.read_text())["cpu"] == "CPU B"


def test_collect_names_a_missing_file(tmp_path: Path) -> None:
    runs = fake_protocol(tmp_path / "runs")
    (runs / "dronet_sl" / "sim" / "protocol=sim,seed=0" / ".hydra" / "hydra.yaml").unlink()
    with pytest.raises(MulvprlError, match=r"hydra\.yaml: missing"):
        collect_runs(runs, tmp_path / "store", provenance("CPU A"))


def checkout(root: Path) -> Path:
    """A checkout with the documents' markers and a store of fake runs and flights."""
    store = store_dir(root, "sim")
    collect_runs(fake_protocol(root / "outputs" / "runs"), store, provenance("CPU A"))
    flights = root / "outputs" / "flights"
    folders = [
        suite_run(flights / system / f"seed={seed}", system, seed, successes)
        for system, rates in (("mulvprl", (4, 3, 4)), ("dronet_sl", (1, 0, 2)))
        for seed, successes in enumerate(rates)
    ]
    collect_flights(folders, flights, store)
    for block in BLOCKS:
        path = root / block.doc
        path.parent.mkdir(parents=True, exist_ok=True)
        if block.name is not None:
            marked = f"{begin_marker(block.name)}\n{end_marker(block.name)}"
            path.write_text(f"# {block.doc.name}\n\nbefore\n{marked}\nafter\n")
    return root


def test_documents_regenerate_from_the_store_and_check_finds_edits(tmp_path: Path) -> None:
    root = checkout(tmp_path)
    assert len(load_store(store_dir(root, "sim")).flights) == 6
    written = write_documents(root)
    assert {p.relative_to(root) for p in written} == {b.doc for b in BLOCKS}
    assert check_documents(root) == [] and write_documents(root) == []
    readme = (root / "README.md").read_text()
    assert readme.startswith("# README.md\n\nbefore\n") and readme.endswith("after\n")
    headline = readme.split(begin_marker("headline"))[1].split(end_marker("headline"))[0]
    assert "3 training seeds, 0, 1, 2" in headline
    assert "development-suite success 0.92 (range 0.75–1.00) over 3 training seeds" in headline
    table7 = (root / "docs" / "experiments" / "table7-analogue.md").read_text()
    assert "| mulvprl |" in table7 and "| dronet_sl |" in table7
    assert "6 suite runs stored in `results/paper/sim/flights`" in table7
    results = (root / "docs" / "RESULTS.md").read_text()
    assert "## Learning curves" in results and "86: 0.9 → 172: 0.7" in results
    # an edited number is found, named and shown; the app exits 1 and writes nothing
    (root / "docs" / "RESULTS.md").write_text(results.replace("0.050 ± 0.000", "0.049 ± 0.000"))
    diffs = check_documents(root)
    assert len(diffs) == 1 and "docs/RESULTS.md (committed)" in diffs[0]
    assert "-| mulvprl | 3 | 0.049" in diffs[0] and "+| mulvprl | 3 | 0.050" in diffs[0]
    assert results_app(["--root", str(root), "--check"]) == 1
    assert results_app(["--root", str(root)]) == 0 and check_documents(root) == []


def test_a_document_without_its_markers_is_an_error_naming_it(tmp_path: Path) -> None:
    root = checkout(tmp_path)
    (root / "README.md").write_text("# no markers\n")
    with pytest.raises(MulvprlError, match=r"README\.md: expected the markers"):
        check_documents(root)
