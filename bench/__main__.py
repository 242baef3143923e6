"""Run every benchmark in turn, each in a fresh process (thread settings and caches do not leak
from one to the next): `python -m bench` (what `make bench` does)."""

import subprocess
import sys
from pathlib import Path

BENCHMARKS = [
    "bench_sim.py",
    "bench_losses.py",
    "bench_train_step.py --compile",  # before bench_data.py, which compares with its figures
    "bench_data.py",
    "bench_stage2.py",
    "bench_memory.py",
    "bench_memory_systems.py",  # the longest: every system's training step at paper sizes
    "bench_streaming.py",
    "bench_systems.py",
    "bench_suite.py",
]

if __name__ == "__main__":
    for script in BENCHMARKS:
        print(f"## {script}", flush=True)
        name, *args = script.split()
        subprocess.run([sys.executable, str(Path(__file__).parent / name), *args], check=True)
