"""The Markdown, CSV and HTML views of a comparison, and the SVG charts."""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest
from fake_runs import fake_metrics, write_run

from mulvprl.compare import build_comparison, find_runs, render_csv, render_html, render_markdown
from mulvprl.compare.charts import nice_ticks


@pytest.fixture
def comparison(sweep: Path):
    return build_comparison(find_runs([sweep])[0], [sweep])


def markdown_rows(text: str) -> dict[str, list[str]]:
    rows = [
        [c.strip() for c in line.strip("|").split(" | ")]
        for line in text.splitlines()
        if line.startswith("| ")
    ]
    return {r[0]: r for r in rows}


def test_markdown_table_is_in_paper_order_with_mean_and_std(comparison) -> None:
    rows = markdown_rows(render_markdown(comparison))
    assert rows["system"][:11] == [
        "system",
        "data",
        "n",
        "params",
        "steer RMSE",
        "EVA",
        "acc_0.1",
        "coll acc",
        "F1",
        "RMSE (constant)",
        "acc (majority)",
    ]
    assert rows["mulvprl"][:6] == [
        "mulvprl",
        "sim",
        "2",
        "1.98 M",
        "0.090 ± 0.014",
        "0.920 ± 0.028",
    ]
    assert rows["dronet_sl"][4] == "0.125 ± 0.007"
    assert rows["mulvprl"][6] == "–"  # acc_0.1 was not reported by these runs
    assert "fps" not in rows["system"] and "model size" not in rows["system"]


def test_markdown_lists_the_failed_run_in_its_own_section(comparison, sweep: Path) -> None:
    text = render_markdown(comparison)
    failed_section = text.split("## Failed or unfinished runs (1)")[1]
    row = markdown_rows(failed_section)[str(sweep / "mulvprl" / "sim" / "seed=2")]
    assert row[1:4] == ["mulvprl", "sim", "2"]
    assert "contrastive done" in row[4] and "head started" in row[4]


def test_csv_has_raw_numbers_and_the_failed_run(comparison, sweep: Path) -> None:
    rows = list(csv.DictReader(io.StringIO(render_csv(comparison))))
    finished = {r["system"]: r for r in rows if r["status"] == "finished"}
    assert float(finished["mulvprl"]["test/steer_rmse_mean"]) == pytest.approx(0.09, abs=1e-12)
    assert float(finished["mulvprl"]["test/steer_rmse_std"]) == pytest.approx(
        math.sqrt(0.0002), abs=1e-12
    )
    assert (
        finished["mulvprl"]["seeds"] == "0;1" and finished["mulvprl"]["params/total"] == "1983234"
    )
    assert finished["dronet_sl"]["test/steer_acc_0.1_n"] == "0"
    (failed,) = [r for r in rows if r["status"] != "finished"]
    assert failed["status"] == "unfinished" and failed["seeds"] == "2"
    assert failed["path"] == str(sweep / "mulvprl" / "sim" / "seed=2")
    assert "no metrics.json" in failed["problem"]


def test_corrupt_run_appears_in_every_output(sweep: Path) -> None:
    write_run(sweep / "dronet_sl" / "sim" / "seed=9", "dronet_sl", seed=9, metrics="{not json")
    comparison = build_comparison(find_runs([sweep])[0], [sweep])
    for text in (render_markdown(comparison), render_csv(comparison), render_html(comparison)):
        assert "seed=9" in text and "corrupt metrics.json" in text


def test_fps_and_model_size_columns_appear_when_reported(tmp_path: Path) -> None:
    for seed, fps in ((0, 5.0), (1, 6.0)):
        metrics = {
            **fake_metrics("mulvprl", "sim", seed, steer_rmse=0.1),
            "inference/fps": fps,
            "model/bytes": 7_900_000,
        }
        write_run(tmp_path / str(seed), seed=seed, metrics=metrics)
    rows = markdown_rows(render_markdown(build_comparison(find_runs([tmp_path])[0], [tmp_path])))
    assert rows["system"][-2:] == ["fps", "model size"]
    assert rows["mulvprl"][-2:] == ["5.5 ± 0.7", "7.9 MB"]


def test_missing_collision_metrics_show_a_dash(tmp_path: Path) -> None:
    write_run(
        tmp_path / "p", "pilotnet_sl", metrics=fake_metrics("pilotnet_sl", "sim", 0, steer_rmse=0.2)
    )
    comparison = build_comparison(find_runs([tmp_path])[0], [tmp_path])
    row = markdown_rows(render_markdown(comparison))["pilotnet_sl"]
    assert row[2:5] == ["1", "1.98 M", "0.200"] and row[7:9] == ["–", "–"]
    html = render_html(comparison)
    assert "collision accuracy" not in html  # no chart for a metric no system reports


def test_html_is_self_contained_with_one_bar_per_system_and_caption(comparison) -> None:
    html = render_html(comparison)
    assert "<script" not in html and not re.search(r"(src|href)=", html)
    assert re.findall(r"https?://[^\"']+", html) == ["http://www.w3.org/2000/svg"] * 3
    charts = re.findall(r"<figure>.*?</figure>", html, flags=re.S)
    assert len(charts) == 3  # RMSE, EVA, collision accuracy on the one dataset
    assert all(
        chart.count("<rect") == 2 and chart.count('class="whisker"') == 2 for chart in charts
    )
    assert "whiskers: ±1 sample standard deviation" in charts[0]
    assert "0.090 ± 0.014" in charts[0] and "Failed or unfinished runs (1)" in html


def test_html_escapes_names(tmp_path: Path) -> None:
    write_run(tmp_path / "r", metrics=fake_metrics("<b>evil</b>", "sim", 0, steer_rmse=0.1))
    html = render_html(build_comparison(find_runs([tmp_path])[0], [tmp_path]))
    assert "<b>evil</b>" not in html and "&lt;b&gt;evil&lt;/b&gt;" in html


def test_nice_ticks_cover_the_range_with_round_steps() -> None:
    np.testing.assert_allclose(nice_ticks(0.0, 0.137), [0.0, 0.05, 0.1, 0.15])
    np.testing.assert_allclose(nice_ticks(-0.3, 0.9), [-0.5, 0.0, 0.5, 1.0])
    np.testing.assert_allclose(nice_ticks(0.5, 0.94), [0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
    assert nice_ticks(0.0, 0.0).size >= 2


def test_runs_scored_on_different_test_frames_are_flagged_in_every_output(
    sweep: Path, tmp_path: Path
) -> None:
    quiet = build_comparison(find_runs([sweep])[0], [sweep])
    assert quiet.frame_set_warnings() == []
    assert "test frames" not in render_markdown(quiet) and "Warning" not in render_html(quiet)
    other = fake_metrics("lstm3d_sl", "sim", 0, steer_rmse=0.2, frames_hash="ab12cd34" + "0" * 32)
    write_run(sweep / "lstm3d_sl" / "sim" / "seed=0", "lstm3d_sl", metrics=other)
    old = fake_metrics("aco_cl", "sim", 0, steer_rmse=0.2)
    del old["test/frames_hash"]  # a run from before the test frames were recorded
    write_run(sweep / "aco_cl" / "sim" / "seed=0", "aco_cl", metrics=old)
    write_run(tmp_path / "hdin", "mulvprl", "hdin", metrics=fake_metrics("mulvprl", "hdin", 0))
    comparison = build_comparison(find_runs([sweep, tmp_path / "hdin"])[0], [sweep])
    (warning,) = comparison.frame_set_warnings()  # hdin's single run is consistent
    assert warning.startswith("sim: the runs were scored on 3 different sets of test frames")
    assert "ab12cd34: lstm3d_sl" in warning and "unrecorded: aco_cl" in warning
    assert "5f0c5f0c: dronet_sl, mulvprl" in warning
    markdown = render_markdown(comparison)
    assert "> **Warning: not every run was scored on the same test frames.**" in markdown
    rows = markdown_rows(markdown)
    assert rows["system"][-1] == "test frames"
    assert (rows["lstm3d_sl"][-1], rows["aco_cl"][-1]) == ("ab12cd34", "unrecorded")
    assert "Warning: not every run was scored on the same test frames." in render_html(comparison)
    csv_rows = list(csv.DictReader(io.StringIO(render_csv(comparison))))
    hashes = {r["system"]: r["test/frames_hash"] for r in csv_rows if r["status"] == "finished"}
    assert hashes["lstm3d_sl"] == "ab12cd34" + "0" * 32 and hashes["aco_cl"] == "unrecorded"
