"""mulvprl-compare on the command line: outputs, warnings on stderr, user errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from fake_runs import fake_metrics, write_run

from mulvprl.apps.compare import main


def test_writes_three_files_into_the_first_dir_and_warns_per_failed_run(
    sweep: Path, capsys
) -> None:
    main([str(sweep)])
    for name in ("comparison.md", "comparison.csv", "comparison.html"):
        assert (sweep / name).is_file()
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"warning: {sweep / 'mulvprl' / 'sim' / 'seed=2'}")
    assert "seed 2" in err[0] and "head started" in err[0]


def test_out_and_metrics_options(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    main(
        [
            str(sweep / "mulvprl"),
            str(sweep / "dronet_sl"),
            "--out",
            str(out),
            "--metrics",
            "steer_rmse",
            "steer_rmse",
            "test/coll_f1",
        ]
    )
    header = next(
        line
        for line in (out / "comparison.md").read_text().splitlines()
        if line.startswith("| system")
    )
    assert header == "| system | data | n | params | steer RMSE | F1 |"
    assert not (sweep / "comparison.md").exists()


def test_no_runs_is_a_one_line_error(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path)])
    assert exit_info.value.code == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no training run found" in err


def test_different_test_frames_are_warned_about_on_stderr(sweep: Path, capsys) -> None:
    other = fake_metrics("lstm3d_sl", "sim", 0, steer_rmse=0.2, frames_hash="9" * 40)
    write_run(sweep / "lstm3d_sl" / "sim" / "seed=0", "lstm3d_sl", metrics=other)
    main([str(sweep)])
    err = capsys.readouterr().err.splitlines()
    assert any(
        line.startswith("warning: sim: the runs were scored on 2 different sets of test frames")
        for line in err
    )
