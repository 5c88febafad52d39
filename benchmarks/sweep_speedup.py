"""A sweep of 50 runs (the thesis's loop from 5 degrees over 50 wheel heights, 2 s each),
serial in this process against the local Dask cluster on this machine's cores.

    python benchmarks/sweep_speedup.py [--runs 50]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from singletrack.sweep import parse_figure, run_sweep

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "fig20_thesis_5deg.yaml"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=50)
    args = parser.parse_args()
    points = [{"body.l_2": float(v)} for v in np.linspace(-0.05, 0.1, args.runs)]
    figure = parse_figure("peak:body.omega_W")
    times = {}
    with tempfile.TemporaryDirectory() as folder:
        for mode in ("serial", "dask"):
            start = time.perf_counter()
            rows = run_sweep(SCENARIO, points, figure, Path(folder) / mode, serial=(mode == "serial"),
                             progress=False)
            times[mode] = time.perf_counter() - start
            assert all(r["status"] == "ok" for r in rows)
    print(f"{args.runs} runs: serial {times['serial']:.1f} s, local Dask cluster (2 workers) {times['dask']:.1f} s, "
          f"speed-up {times['serial'] / times['dask']:.2f}")


if __name__ == "__main__":
    main()
