"""The results table printed at the end of a run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from mulvprl.apps.console import pasteable


def print_results(metrics: dict[str, Any], run_dir: Path) -> None:
    table = Table(
        title=f"{metrics.get('system')} on {metrics.get('data')} (seed {metrics.get('seed')})"
    )
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, value in metrics.items():
        if isinstance(value, float | int) and "/" in key:
            table.add_row(key, f"{value:.4f}" if isinstance(value, float) else f"{value:,}")
    console = Console()
    console.print(table)
    # Not wrapped: a path broken over two lines cannot be pasted.
    console.print(f"Results: {pasteable(run_dir / 'metrics.json')}", soft_wrap=True)
