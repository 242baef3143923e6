"""The sealed suite's ledger: appending, reading, the Markdown table, the code's state, and that
the committed ledger holds only well-formed lines."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from mulvprl.errors import MulvprlError
from mulvprl.ledger import (
    HEADLINE,
    LEDGER_FILE,
    append_line,
    check_writable,
    code_state,
    cpu_model,
    ledger_table,
    main,
    read_ledger,
    vector_units,
)

REPO = Path(__file__).resolve().parents[1]
REQUIRED = (  # what every line says (tests/control/test_fly_suite_app.py writes one by flying)
    "date",
    "decision",
    "suite",
    "suite_hash",
    "flight_seeds",
    "policy",
    "system",
    "ckpt_sha256",
    "coll_ckpt_sha256",
    "commit",
    "dirty",
    "cpu",
    "run_dir",
    "scores",
)


def line(**changes) -> dict:
    return {
        "date": "2027-01-02T03:04:05Z",
        "decision": "final: MulVPRL | DroNet",
        "suite": "sealed",
        "suite_hash": "8b91906924502a97",
        "flight_seeds": [0, 1],
        "policy": "model",
        "system": "mulvprl",
        "training_seed": 2,
        "ckpt_sha256": "ab" * 32,
        "coll_ckpt_sha256": None,
        "commit": "0123456789abcdef" * 2 + "01234567",
        "dirty": False,
        "cpu": "AMD EPYC",
        "run_dir": "outputs/flights/x/suite=sealed/default",
        "scores": {
            "suite/flights": 120,
            "suite/success": 0.75,
            "suite/success_lo": 0.66,
            "suite/success_hi": 0.82,
            "suite/progress": 0.8,
            "suite/collisions_per_km": 3.25,
            "suite/trapped_rate": 0.05,
            "suite/spl": 0.712,
            "suite/exploration/success": 0.6,
        },
        **changes,
    }


def test_lines_are_appended_and_read_back_in_order(tmp_path: Path) -> None:
    ledger = tmp_path / "results" / "ledger.jsonl"
    assert read_ledger(ledger) == []
    check_writable(ledger)  # creates an empty file, and its folder
    assert ledger.read_text() == ""
    append_line(ledger, line())
    append_line(ledger, line(decision="second"))
    assert [x["decision"] for x in read_ledger(ledger)] == ["final: MulVPRL | DroNet", "second"]
    assert len(ledger.read_text().splitlines()) == 2


def test_the_table_has_a_row_per_flight(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    reference = line(
        policy="straight", system="straight", training_seed=None, ckpt_sha256=None, dirty=True
    )
    table = ledger_table([line(), reference]).splitlines()
    cells = [row.replace("\\|", "").count("|") for row in table]
    assert len(table) == 4 and cells == [16] * 4
    assert "final: MulVPRL \\| DroNet" in table[2]  # a | in a decision stays in its cell
    assert "mulvprl (seed 2)" in table[2] and "`abababababab`" in table[2]
    assert "sealed@8b919069 seeds=0,1" in table[2] and "75% [66%, 82%]" in table[2]
    assert "| 80% | 0.71 | 60% | 3.2 |" in table[2] and "01234567 |" in table[2]
    assert "| straight | – |" in table[3] and "(dirty)" in table[3]
    ledger = tmp_path / "ledger.jsonl"
    main([str(ledger)])
    assert "no flight of the sealed suite yet" in capsys.readouterr().out
    append_line(ledger, line())
    main([str(ledger)])
    assert capsys.readouterr().out == ledger_table([line()])


def test_a_broken_line_is_named(tmp_path: Path) -> None:
    ledger = tmp_path / "ledger.jsonl"
    ledger.write_text(json.dumps(line()) + "\n{not json\n")
    with pytest.raises(MulvprlError, match=r"ledger.jsonl:2: not a JSON line"):
        read_ledger(ledger)
    with pytest.raises(SystemExit, match=r"ledger.jsonl:2"):
        main([str(ledger)])
    (tmp_path / "file").write_text("")
    with pytest.raises(MulvprlError, match=r"ledger=.*cannot append"):
        check_writable(tmp_path / "file" / "ledger.jsonl")


def test_the_code_state_is_the_commit_and_whether_the_tree_differs(tmp_path: Path) -> None:
    assert code_state(tmp_path) == ("unknown", None)  # no git work tree
    repo = tmp_path / "repo"
    git = ("git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t")
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / "code.py").write_text("x = 1\n")
    subprocess.run([*git, "add", "code.py"], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "c"], check=True)
    head = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout
    assert code_state(repo) == (head.strip(), False)
    (repo / "results").mkdir()
    (repo / "results" / "ledger.jsonl").write_text("{}\n")  # the ledger does not count
    (repo / "docs").mkdir()
    (repo / "docs" / "study.md").write_text("table\n")  # nor a document a study rewrites
    assert code_state(repo) == (head.strip(), False)
    (repo / "code.py").write_text("x = 2\n")
    assert code_state(repo) == (head.strip(), True)
    assert cpu_model()


def test_the_cpu_is_named_with_the_vector_units_that_pick_the_kernels() -> None:
    assert vector_units(["fpu", "avx", "avx2", "avx512f", "amx_tile"]) == "AVX-512 + AMX"
    assert vector_units(["fpu", "avx", "avx2", "avx512f", "avx512bw"]) == "AVX-512"
    assert vector_units(["fpu", "avx", "avx2"]) == "AVX2"
    assert vector_units(["fpu", "sse4_2"]) == "" and vector_units([]) == ""


def test_the_committed_ledger_holds_only_whole_lines() -> None:
    # absent or empty until the lead's first flight of the sealed suite; never a made-up line
    for entry in read_ledger(REPO / LEDGER_FILE):
        assert set(REQUIRED) <= set(entry) and entry["suite"] == "sealed"
        assert entry["decision"].strip() and set(entry["scores"]) <= set(HEADLINE)
