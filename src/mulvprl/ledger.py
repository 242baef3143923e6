"""The sealed suite's ledger: one JSON line per flight of `suite=sealed`, appended to
`results/ledger.jsonl` below the project root, saying what flew (checkpoint sha256), how (camera,
noise, controller, limits), which code (commit, dirty), on which CPU, when, the suite's hash and
flight seeds, the headline scores, the run folder, and the decision the flight was for.

`python -m mulvprl.ledger [LEDGER]` prints it as a Markdown table (`ledger_table`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from mulvprl.errors import MulvprlError

LEDGER_FILE = Path("results") / "ledger.jsonl"  # below the project root (paths.root_dir)
# metrics.json's keys that a line keeps: "suite/flights" and mulvprl.control.runs.SUITE_METRICS,
# written out here so that the ledger needs no torch (tests/control/test_scores.py checks it)
HEADLINE = (
    "suite/flights",
    "suite/success",
    "suite/success_lo",
    "suite/success_hi",
    "suite/progress",
    "suite/collisions_per_km",
    "suite/trapped_rate",
    "suite/mean_speed",
    "suite/spl",
    "suite/exploration/success",
    "suite/exploration/coverage_m2",
    "suite/exploration/collision_free_time_s",
)
_CODE = Path(__file__).resolve().parent


def _git(where: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(where), *args], capture_output=True, text=True, timeout=30
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout if done.returncode == 0 else None


def code_state(where: Path = _CODE) -> tuple[str, bool | None]:
    """The commit checked out where the code lives and whether the work tree differs from it
    (files under results/ and docs/ do not count: the ledger is one, and a study rewrites its
    results and its document as it flies); ("unknown", None) outside git."""
    commit = _git(where, "rev-parse", "HEAD")
    if commit is None:
        return "unknown", None
    status = _git(
        where, "status", "--porcelain", "--", ":/", ":(top,exclude)results", ":(top,exclude)docs"
    )
    return commit.strip(), None if status is None else bool(status.strip())


def cpu_model() -> str:
    """`lscpu`'s Model name, else /proc/cpuinfo's model name, else what platform says; with the
    widest vector units the CPU has (`vector_units`), which pick torch's kernels: two CPUs of
    one model name can differ there, and then the same seed trains to other numbers."""
    try:
        lines = subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()
    except OSError:
        lines = []
    try:
        cpuinfo = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        cpuinfo = []
    if not any(line.startswith("Model name") for line in lines):
        lines = cpuinfo
    names = [
        line.split(":", 1)[1].strip()
        for line in lines
        if line.lower().startswith("model name") and ":" in line
    ]
    name = names[0] if names else platform.processor() or "unknown CPU"
    flags = [line.split(":", 1)[1].split() for line in cpuinfo if line.startswith("flags")]
    units = vector_units(flags[0] if flags else [])
    return f"{name} ({units})" if units else name


def vector_units(flags: Sequence[str]) -> str:
    """The widest x86 vector and matrix units among /proc/cpuinfo's `flags`: "AVX-512 + AMX",
    "AVX-512", "AVX2", "AVX"; "" when none is listed (another architecture, or no flags)."""
    have = set(flags)
    widest = (("avx512f", "AVX-512"), ("avx2", "AVX2"), ("avx", "AVX"))
    vector = next((name for flag, name in widest if flag in have), "")
    return f"{vector} + AMX" if vector and "amx_tile" in have else vector


def ledger_line(
    decision: str,
    manifest: Mapping[str, Any],
    metrics: Mapping[str, Any],
    run_dir: Path,
    checkpoint_sha256: Mapping[str, str | None],
    threads: int,
) -> dict[str, Any]:
    """The ledger's record of one suite run from its manifest.json and metrics.json;
    `checkpoint_sha256` maps "ckpt" and "coll_ckpt" to their files' sha256 (None: no file)."""
    commit, dirty = code_state()
    return {
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "decision": decision,
        "suite": manifest["suite"],
        "suite_hash": manifest["hash"],
        "flight_seeds": list(manifest["flight_seeds"]),
        "policy": manifest["policy"],
        "system": manifest["system"],
        "training_seed": manifest["training_seed"],
        "training_variant": metrics.get("training_variant", ""),
        "ckpt": manifest["ckpt"],
        "ckpt_sha256": checkpoint_sha256.get("ckpt"),
        "coll_ckpt": manifest["coll_ckpt"],
        "coll_ckpt_sha256": checkpoint_sha256.get("coll_ckpt"),
        "calibration": manifest.get("calibration"),
        # how it flew: a flight under other settings is another measurement
        **{key: manifest.get(key) for key in ("camera", "noise", "controller", "limits")},
        "commit": commit,
        "dirty": dirty,
        "cpu": cpu_model(),
        "threads": threads,
        "run_dir": str(run_dir),
        "scores": {key: metrics[key] for key in HEADLINE if key in metrics},
    }


def check_writable(path: Path) -> None:
    """Fail before a flight, not after it, when its line could not be appended."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "a"):
            pass
    except OSError as error:
        raise MulvprlError(f"ledger={path}: cannot append to it ({error.strerror})") from error


def append_line(path: Path, line: Mapping[str, Any]) -> None:
    """Append `line` as one JSON line in one write (lines of parallel flights do not interleave)."""
    data = (json.dumps(line, sort_keys=True) + "\n").encode()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as error:
        raise MulvprlError(f"ledger={path}: cannot append to it ({error.strerror})") from error


def read_ledger(path: Path) -> list[dict[str, Any]]:
    """The ledger's lines, oldest first; none when the file does not exist yet."""
    if not path.is_file():
        return []
    lines = []
    for number, text in enumerate(path.read_text().splitlines(), 1):
        if not text.strip():
            continue
        try:
            lines.append(json.loads(text))
        except json.JSONDecodeError as error:
            raise MulvprlError(f"{path}:{number}: not a JSON line ({error.msg})") from error
    return lines


def _cell(value: Any) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def _share(value: Any) -> str:
    return "–" if value is None else f"{value:.0%}"


def ledger_table(lines: Sequence[Mapping[str, Any]]) -> str:
    """A Markdown table of the ledger, a row per flight of the sealed suite, oldest first."""
    header = (
        "| date (UTC) | decision | system | checkpoint | suite | flights | success [95% CI] "
        "| progress | SPL | explored | collisions/km | trapped | commit | CPU | run |"
    )
    rows = [header, "|" + "---|" * header.count(" | ") + "---|"]
    for line in lines:
        s = line.get("scores", {})
        seed = line.get("training_seed")
        system = line.get("system") if seed is None else f"{line.get('system')} (seed {seed})"
        sha = line.get("ckpt_sha256")
        collisions = s.get("suite/collisions_per_km")
        commit = str(line.get("commit", "unknown"))[:8] + (" (dirty)" if line.get("dirty") else "")
        seeds = ",".join(str(x) for x in line.get("flight_seeds", []))
        cells = [
            line.get("date", ""),
            line.get("decision", ""),
            system,
            "–" if sha is None else f"`{sha[:12]}`",
            f"{line.get('suite')}@{str(line.get('suite_hash', ''))[:8]} seeds={seeds}",
            s.get("suite/flights", "–"),
            f"{_share(s.get('suite/success'))} [{_share(s.get('suite/success_lo'))}, "
            f"{_share(s.get('suite/success_hi'))}]",
            _share(s.get("suite/progress")),
            "–" if s.get("suite/spl") is None else f"{s['suite/spl']:.2f}",
            _share(s.get("suite/exploration/success")),
            "–" if collisions is None else f"{collisions:.1f}",
            _share(s.get("suite/trapped_rate")),
            commit,
            line.get("cpu", ""),
            line.get("run_dir", ""),
        ]
        rows.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(rows) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m mulvprl.ledger", description="The sealed suite's ledger as Markdown."
    )
    default = Path(os.environ.get("MULVPRL_ROOT", ".")) / LEDGER_FILE
    parser.add_argument("ledger", nargs="?", type=Path, default=default, help=f"({default})")
    args = parser.parse_args(argv)
    try:
        lines = read_ledger(args.ledger)
    except MulvprlError as error:
        raise SystemExit(f"python -m mulvprl.ledger: {error}") from None
    if not lines:
        print(f"{args.ledger}: no flight of the sealed suite yet")
        return
    print(ledger_table(lines), end="")


if __name__ == "__main__":
    main()
