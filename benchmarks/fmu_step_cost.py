"""Cost of one doStep of each FMU through fmpy, and of its class's do_step alone, now
against an earlier revision's.

    python benchmarks/fmu_step_cost.py                      # against the revision before the written-out RK4
    python benchmarks/fmu_step_cost.py --before REV --rounds 7 --steps 20000

Both revisions' FMUs are built (the earlier one from a temporary git worktree). FMUs of
two revisions cannot share a process (they bundle modules of the same names), so each
round measures them in two fresh processes, one after the other, alternating which goes
first. Each process steps every FMU at 1 ms with typical inputs held and reports the
median fmpy doStep time; the round's ratio is before / now. Two more processes per round
step each FMU's class in-process (``do_step`` called from Python, what the FMU's own code
costs without pythonfmu's C++-to-Python crossing and fmpy's wrapper). Printed: the medians
over the rounds, the median ratios, and whether both revisions' FMUs ended in the same
state (bit for bit). The Encoder has no dynamics: its FMI figure is the call overhead alone.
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

BEFORE = "a7e22aa"  # the last revision with the generic RK4 in the body and pythonfmu's accessors

INPUTS = {
    "DCMotor": {"U": 6.0, "omega": 3.0},
    "ReactionWheelBody": {"tau": 0.01},
    "GyroGimbal": {"omega_G_cmd": 0.5},
    "PlanarKinematics": {"v_cmd": 1.0, "alpha_cmd": 0.1},
    "GyroSensor": {"omega": 0.2},
    "Encoder": {"phi": 1.0},
    "BalanceController": {"gyro_counts": 600, "encoder_count": 10},
    "StateFeedback": {"phi_B": 0.01},
    "GimbalFeedback": {"phi_B": 0.01},
    "SteeringController": {"v": 1.0, "theta": 0.1},
}  # the NXTRobot needs a brick: not measured
START = {"BalanceController": {"calibration_time": 0.0, "estimator": 1, "sample_period": 0.001},
         "ReactionWheelBody": {"phi_B": 3.0, "ground_contact": False}}  # hanging: it swings, never lies


def measure(folder: Path, steps: int) -> dict:
    """{FMU: (median doStep us, final outputs)} for the FMUs in ``folder`` (run in a child process)."""
    from cosim.slave import FmuSlave

    results = {}
    for name, inputs in INPUTS.items():
        with FmuSlave(folder / f"{name}.fmu") as slave:
            slave.initialize(start_values=START.get(name, {}))
            slave.set(inputs)
            fmu, samples, t = slave._fmu, [], 0.0
            for _ in range(steps):
                start = time.perf_counter_ns()
                fmu.doStep(t, 1e-3)
                samples.append((time.perf_counter_ns() - start) / 1000.0)
                t += 1e-3
            outputs = sorted(v.name for v in slave.model.modelVariables if v.causality == "output")
            results[name] = (statistics.median(samples), [repr(slave.get(o)) for o in outputs])
    return results


def measure_classes(steps: int) -> dict:
    """{FMU: median do_step us} of the FMU classes importable here, stepped in-process."""
    import importlib
    from pythonfmu import Boolean, Integer, Real
    from fmus import FMU_MODULES

    results = {}
    for name, inputs in INPUTS.items():
        instance = getattr(importlib.import_module(FMU_MODULES[name]), name)(instance_name="bench", resources=None)
        variables = {v.name: (reference, v) for reference, v in instance.vars.items()}

        def assign(values):
            for variable_name, value in values.items():
                reference, variable = variables[variable_name]
                setter = {Real: instance.set_real, Integer: instance.set_integer, Boolean: instance.set_boolean}
                setter[type(variable)]([reference], [value])
        assign(START.get(name, {}))
        instance.enter_initialization_mode()
        instance.exit_initialization_mode()
        assign(inputs)
        step, times = instance.do_step, [k * 1e-3 for k in range(steps)]
        start = time.perf_counter()
        for t in times:  # the loop timed whole: a timer per call would cost a third of a body's step
            step(t, 1e-3)
        results[name] = 1e6 * (time.perf_counter() - start) / steps
    return results


def build(source: Path, folder: Path):
    subprocess.run([sys.executable, "-c", f"from fmus.build import build_all; build_all({str(folder)!r})"],
                   cwd=source, env={**os.environ, "PYTHONPATH": str(source)}, check=True)


def in_child(folder: Path, steps: int) -> dict:
    done = subprocess.run([sys.executable, __file__, "--measure", str(folder), "--steps", str(steps)],
                          cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def classes_in_child(source: Path, steps: int) -> dict:
    done = subprocess.run([sys.executable, __file__, "--measure-classes", "--steps", str(steps)],
                          cwd=source, env={**os.environ, "PYTHONPATH": str(source)}, capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default=BEFORE, help=f"the earlier revision (default {BEFORE})")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--measure", type=Path, help=argparse.SUPPRESS)  # the child processes' jobs
    parser.add_argument("--measure-classes", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(args.measure, args.steps)))
        return
    if args.measure_classes:
        print(json.dumps(measure_classes(args.steps)))
        return
    with tempfile.TemporaryDirectory(prefix="fmu_step_cost_") as scratch:
        scratch = Path(scratch)
        with checked_out(args.before, scratch / "worktree") as old:
            build(old, scratch / "before")
            rounds, classes = [], []
            for number in range(args.rounds):
                order = ("before", "now") if number % 2 == 0 else ("now", "before")
                if number == 0:
                    build(ROOT, scratch / "now")
                rounds.append({label: in_child(scratch / label, args.steps) for label in order})
                classes.append({label: classes_in_child(old if label == "before" else ROOT, args.steps)
                                for label in order})
    print(f"1 ms steps, {args.steps} per FMU and process, {args.rounds} rounds; before = {args.before}")
    print(f"{'FMU':<20}{'doStep through fmpy: before us':>31}{'now us':>8}{'speed-up':>10}"
          f"{'class do_step: before us':>26}{'now us':>8}{'speed-up':>10}  same end state")
    for name in INPUTS:
        fmi = _medians([r["before"][name][0] for r in rounds], [r["now"][name][0] for r in rounds])
        alone = _medians([c["before"][name] for c in classes], [c["now"][name] for c in classes])
        same = rounds[0]["before"][name][1] == rounds[0]["now"][name][1]
        print(f"{name:<20}{fmi[0]:>31.1f}{fmi[1]:>8.1f}{fmi[2]:>9.2f}x{alone[0]:>26.2f}{alone[1]:>8.2f}"
              f"{alone[2]:>9.2f}x  {same}")


def _medians(before: list, now: list) -> tuple:
    """(median before, median now, median of the per-round ratios before / now)."""
    return statistics.median(before), statistics.median(now), statistics.median(b / n for b, n in zip(before, now))


if __name__ == "__main__":
    main()
