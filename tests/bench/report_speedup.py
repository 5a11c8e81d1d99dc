"""The default full report's wall time with one local worker against two (issue 9's
"at least 1.8 times faster on 2 cores").

Runs ``mechval report --jobs 1`` and ``--jobs 2`` back to back, each into a fresh results
file and folder (nothing reused), alternating which goes first, and prints per command:
its wall time, the sweep's part of it (as the report states it), the CPU seconds it and its
workers used, and the ratio of the walls. The CPU seconds say how much work there was
whatever else the machine was doing; the walls are only comparable on a quiet machine.

    python -m tests.bench.report_speedup            # one pair, the full report (minutes)
    python -m tests.bench.report_speedup --repeat 2 --quick
"""

from __future__ import annotations

import argparse
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SWEEP_TIME = re.compile(r"Time: ([0-9.]+) s wall clock for the whole sweep")


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def time_report(jobs: int, folder: Path, extra: list[str]) -> tuple[float, float, float]:
    """Wall seconds, the sweep's wall seconds and CPU seconds of one ``mechval report``."""
    out = folder / f"out-{jobs}"
    command = [sys.executable, "-m", "mechval.cli", "report", "--quiet", "--jobs", str(jobs)]
    command += ["--db", str(folder / f"jobs-{jobs}.sqlite"), "--out", str(out), *extra]
    cpu, started = _children_cpu(), time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    sweep = float(SWEEP_TIME.search((out / "README.md").read_text()).group(1))
    return wall, sweep, _children_cpu() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="pairs of commands")
    parser.add_argument("--quick", action="store_true", help="the plans' small versions")
    parser.add_argument("--first", type=int, choices=(1, 2), default=1, help="jobs of the first")
    args = parser.parse_args()
    extra = ["--quick"] if args.quick else []
    walls: dict[int, list[float]] = {1: [], 2: []}
    for pair in range(args.repeat):
        order = (args.first, 3 - args.first) if pair % 2 == 0 else (3 - args.first, args.first)
        with tempfile.TemporaryDirectory() as folder:
            for jobs in order:
                wall, sweep, cpu = time_report(jobs, Path(folder), extra)
                walls[jobs].append(wall)
                print(
                    f"pair {pair + 1}, --jobs {jobs}: {wall:6.1f} s wall (sweep {sweep:6.1f} s, "
                    f"pages and the rest {wall - sweep:6.1f} s), {cpu:6.1f} s CPU",
                    flush=True,
                )
        print(f"pair {pair + 1}: speed-up {walls[1][-1] / walls[2][-1]:.2f}", flush=True)
    one, two = statistics.median(walls[1]), statistics.median(walls[2])
    print(f"median walls: --jobs 1 {one:.1f} s, --jobs 2 {two:.1f} s: speed-up {one / two:.2f}")


if __name__ == "__main__":
    main()
