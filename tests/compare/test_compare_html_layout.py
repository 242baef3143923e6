"""The HTML comparison fits a 1,400 px window, charts only runs scored on the same frames, and
charts flight runs too."""

from __future__ import annotations

import re
from pathlib import Path

from fake_runs import fake_metrics, write_run

from mulvprl.compare import build_comparison, find_runs, render_html


def _figures(html: str) -> list[str]:
    return re.findall(r"<figure>.*?</figure>", html, flags=re.S)


def test_wide_tables_scroll_in_their_box_and_charts_shrink_to_the_page(sweep: Path) -> None:
    long = tuple(f"model.encoder.option_{i}=a_rather_long_value_{i}" for i in range(6))
    write_run(
        sweep / "wide",
        "mulvprl",
        seed=5,
        metrics=fake_metrics("mulvprl", "sim", 5, steer_rmse=0.1),
        overrides=long,
    )
    html = render_html(build_comparison(find_runs([sweep])[0], [sweep]))
    assert html.count("<table") == html.count("<div class='scroll'>\n<table")
    assert re.search(r"\.scroll \{[^}]*overflow-x: auto", html)
    assert re.search(r"svg \{[^}]*max-width: 100%", html)  # charts scale down, never overflow
    assert "body {" in html and "box-sizing: border-box" in html
    for width in re.findall(r'<svg [^>]*width="(\d+)"', html):
        assert int(width) <= 800  # a long label is cut short (the whole one on hover)
    assert ",<wbr>" in html  # long overrides wrap at their commas


def test_charts_never_put_runs_scored_on_different_frames_side_by_side(sweep: Path) -> None:
    other = fake_metrics("lstm3d_sl", "sim", 0, steer_rmse=0.2, frames_hash="ab12cd34" + "0" * 32)
    write_run(sweep / "lstm3d_sl" / "sim" / "seed=0", "lstm3d_sl", metrics=other)
    html = render_html(build_comparison(find_runs([sweep])[0], [sweep]))
    rmse = [f for f in _figures(html) if "steering RMSE" in f]
    assert len(rmse) == 2
    for figure in rmse:
        assert ("lstm3d_sl" in figure) != ("mulvprl" in figure)
    assert any("test frames ab12cd34" in f for f in rmse)
    assert any("test frames 5f0c5f0c" in f for f in rmse)
    assert "2 different sets of test frames" in html


def test_flight_runs_get_charts_with_a_dot_per_seed(tmp_path: Path) -> None:
    for system, base in (("mulvprl", 0.8), ("expert", 1.0)):
        for seed in (0, 1, 2):
            metrics = {
                "system": system,
                "data": "heldout@1a2b3c4d/seeds=0,1",
                "seed": seed,
                "suite/success": base - 0.1 * seed,
                "suite/progress": 0.9,
            }
            write_run(tmp_path / system / str(seed), system, "heldout", seed, metrics)
    other = {"system": "mulvprl", "data": "heldout@99999999/seeds=0,1", "seed": 0}
    write_run(tmp_path / "other", "mulvprl", "heldout", 0, {**other, "suite/success": 0.1})
    html = render_html(build_comparison(find_runs([tmp_path])[0], [tmp_path]))
    success = [f for f in _figures(html) if "suite success" in f]
    assert len(success) == 2  # one per suite: flights of other worlds or seeds never compare
    (main,) = [f for f in success if "1a2b3c4d" in f]
    assert main.count("<rect") == 2 and main.count('class="seed"') == 6
    assert "0.70 ± 0.10" in main and "mulvprl" in main and "expert" in main
