"""Sweeps of the thesis's loop from 5 degrees over the wheel's height (2 s each): the default
(a process per core, each preparing the scenario once) against ``--serial``, as whole
``singletrack sweep`` processes, interleaved.

    python benchmarks/sweep_speedup.py [--points 24 50] [--repeats 3]

Prints, per sweep size, the median wall time of both and the median of the per-pair
speed-ups, and whether both found the same figures.
"""

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from worktree import ROOT

SCENARIO = ROOT / "scenarios" / "fig20_thesis_5deg.yaml"


def sweep(points: int, folder: Path, serial: bool) -> tuple[float, list]:
    """Wall time of one sweep process and its figures, in grid order."""
    heights = ",".join(f"{v:.6g}" for v in np.linspace(-0.05, 0.1, points))
    command = [sys.executable, "-m", "singletrack.cli", "sweep", str(SCENARIO), "--grid", f"body.l_2={heights}",
               "--figure", "peak:body.omega_W", "-o", str(folder)] + (["--serial"] if serial else [])
    started = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, cwd=ROOT)
    seconds = time.perf_counter() - started
    with (folder / "sweep.csv").open() as handle:
        rows = sorted((float(r["body.l_2"]), r["figure"]) for r in csv.DictReader(handle))
    return seconds, [figure for _, figure in rows]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, nargs="+", default=[24, 50])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="sweep_speedup_") as scratch:
        scratch = Path(scratch)
        sweep(2, scratch / "warm-up", serial=True)  # builds the FMUs once
        print(f"{'points':>6} {'serial s':>9} {'default s':>10} {'speed-up':>9}  same figures")
        for points in args.points:
            times = {"serial": [], "default": []}
            figures = {}
            for repeat in range(args.repeats):
                order = ("serial", "default") if repeat % 2 == 0 else ("default", "serial")
                for mode in order:
                    seconds, figures[mode] = sweep(points, scratch / f"{points}_{mode}_{repeat}", mode == "serial")
                    times[mode].append(seconds)
            ratio = statistics.median(s / d for s, d in zip(times["serial"], times["default"]))
            print(f"{points:>6} {statistics.median(times['serial']):>9.2f} {statistics.median(times['default']):>10.2f} "
                  f"{ratio:>8.2f}x  {figures['serial'] == figures['default']}")


if __name__ == "__main__":
    main()
