"""Many runs of one system through the front door: ``singletrack roa --thesis`` (a bisection,
about 45 closed-loop runs) and a grey-box fit (``singletrack identify --model greybox``, a
least-squares fit of about 40 co-simulations), each as a whole process, against the same
commands of an earlier revision (files, YAML and a CSV per run), interleaved; and the step
loop of one 20 s run (``singletrack run identification_hanging``: four FMUs at 1 ms), in
microseconds per macro step from its summary.

    python benchmarks/front_door.py                 # against the revision before the in-memory front door
    python benchmarks/front_door.py --before REV --repeats 5

The earlier revision is checked out into a temporary git worktree and run with this venv's
packages. Prints each command's median wall time for both, the median of the per-pair
ratios, and whether both printed the same answer (for the grey box: the four parameters the
data shows, within 0.1 %).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from worktree import ROOT, checked_out

BEFORE = "403f0fe"  # the last revision with files as the only way in


def timed(command, cwd, env):
    started = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, command))} failed: {done.stderr.strip()}")
    return time.perf_counter() - started, done.stdout


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default=BEFORE, help=f"the earlier revision (default {BEFORE})")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="front_door_") as scratch:
        scratch = Path(scratch)
        with checked_out(args.before, scratch / "before") as old:
            compare(old, scratch, args.repeats)


def compare(old: Path, scratch: Path, repeats: int):
    env = {k: v for k, v in os.environ.items() if k != "SINGLETRACK_BUILD_DIR"}
    old_env = {**env, "PYTHONPATH": str(old)}
    data = scratch / "hanging.csv"
    timed([sys.executable, "-m", "singletrack.cli", "run", str(ROOT / "scenarios" / "identification_hanging.yaml"),
           "-o", str(scratch / "hanging")], ROOT, env)
    (scratch / "hanging" / "result.csv").rename(data)
    commands = {
        "roa --thesis": (["roa", "--thesis", "--json"], ["roa", "--thesis", "--json"]),
        "identify greybox": (["identify", str(data), "--model", "greybox", "--input", "motor.U", "--every", "5",
                              "-o", str(scratch / "old_id")],
                             ["identify", str(data), "--model", "greybox", "--input", "motor.U", "--every", "5",
                              "-o", str(scratch / "new_id")]),
    }
    hanging = ROOT / "scenarios" / "identification_hanging.yaml"
    commands["run (loop us/step)"] = (["run", str(hanging), "-o", str(scratch / "old_run")],
                                      ["run", str(hanging), "-o", str(scratch / "new_run")])
    runs = {name: {"before": [], "now": []} for name in commands}
    answers = {name: {} for name in commands}
    for round_number in range(repeats + 1):  # round 0 builds the FMUs of both and is not counted
        for name, (before, now) in commands.items():
            for label, module, cwd, environment, arguments in (
                    ("before", "cosim.cli", old, old_env, before), ("now", "singletrack.cli", ROOT, env, now)):
                seconds, output = timed([sys.executable, "-m", module, *arguments], cwd, environment)
                if name.startswith("run"):  # the step loop alone, per macro step
                    summary = json.loads((Path(arguments[-1]) / "summary.json").read_text())
                    seconds = 1e6 * summary["step_loop_time_s"] / summary["macro_steps"]
                    output = summary["rows"]
                if round_number:
                    runs[name][label].append(seconds)
                answers[name][label] = output
    print(f"{'command':<20} {'before':>8} {'now':>8} {'speed-up':>9}  same answer   (s, or us/step)")
    for name, times in runs.items():
        ratios = [b / n for b, n in zip(times["before"], times["now"])]
        same = _same(name, answers[name]["before"], answers[name]["now"])
        print(f"{name:<20} {statistics.median(times['before']):8.2f} {statistics.median(times['now']):8.2f} "
              f"{statistics.median(ratios):8.2f}x  {same}")


def _same(name, before, now):
    if name.startswith("run"):
        return before == now
    if name.startswith("roa"):
        return [r["max_angle_rad"] for r in json.loads(before)] == [r["max_angle_rad"] for r in json.loads(now)]
    # the grey box: since aae2602 k_W, which the data cannot see, keeps its start value instead
    # of drifting to 1e-24, and the fit moves the four others by far less than their errors
    old, new = _estimates(before), _estimates(now)
    return "the four within 0.1 %" if all(abs(new[k] / old[k] - 1) < 1e-3 for k in ("J_B", "J_W", "k_B", "l")) \
        else f"no: {old} against {new}"


def _estimates(report: str) -> dict:
    """{parameter: estimate} from a grey-box report's table."""
    rows = (line.split("|") for line in report.splitlines() if line.startswith("| ") and "---" not in line)
    return {cells[1].strip(): float(cells[2]) for cells in rows if cells[1].strip() in ("J_B", "J_W", "k_B", "k_W", "l")}


if __name__ == "__main__":
    main()
