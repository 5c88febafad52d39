"""The master against a minimal hand-written fmpy loop over the same FMUs: the standard
plant (DC motor, body hanging, gyro, encoder at 1 ms, Jacobi), interleaved.

    python benchmarks/master_vs_hand_loop.py [--seconds 10] [--rounds 5]
    python benchmarks/master_vs_hand_loop.py --processes     # whole processes, writing CSVs
    python benchmarks/master_vs_hand_loop.py --processes --closed-loop   # balance_from_5deg.yaml
    python benchmarks/master_vs_hand_loop.py --count-calls   # the master's FMI calls a step

The hand loop makes one get, one set and one doStep per component and macro step (12 FMI
calls) through fmpy's FMU2Slave; the master runs the same system, recording the same
outputs. In one process (the default) the master runs from a mapping, in memory, against
the hand loop and against the floor loop: the same 12 calls straight into the FMU
libraries (as the master makes them), values moved by hand, nothing else; run once more
with every call timed, the floor gives the time inside the FMU calls. Printed are
microseconds per macro step (medians over the rounds), the medians of the per-round
ratios, the master's own time (its step loop less the time inside the FMU calls) as a
share of the latter, and whether all produced the same numbers bit for bit. With
``--processes``, ``singletrack run --no-plots`` of the scenario written to a file against a
process running the hand loop and writing its rows as CSV: the wall times, their median
ratio, and whether the CSVs hold the same numbers. ``--closed-loop`` does that for the
shipped ``balance_from_5deg`` (the plant at 1 ms, Gauss-Seidel, the BalanceController every
10 ms, the stand released at 5 s) against a Gauss-Seidel hand loop of its own.
"""

import argparse
import ctypes
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2ValueReference

import cosim
from fmus.build import fmu_path

STEP = 1e-3
U = 4.0  # V, held
BODY_START = {"phi_B": 3.0, "ground_contact": False}
RECORD = ["body.omega_B", "body.phi_rel", "body.omega_rel", "motor.tau", "motor.i", "gyro.counts", "encoder.count"]
CLOSED_LOOP = Path(__file__).resolve().parent.parent / "scenarios" / "balance_from_5deg.yaml"
CLOSED_LOOP_RECORD = ["body.phi_B", "body.omega_B", "body.omega_W", "motor.tau", "controller.U", "controller.phi_B_hat",
                      "controller.omega_B_hat", "controller.bias_hat", "controller.calibrating"]


def scenario(seconds: float) -> dict:
    return {
        "components": {
            "motor": {"fmu": "DCMotor", "parameters": {"n_motors": 2}, "start": {"U": U}},
            "body": {"fmu": "ReactionWheelBody", "start": {"phi_B": BODY_START["phi_B"]},
                     "parameters": {"ground_contact": BODY_START["ground_contact"]}},
            "gyro": {"fmu": "GyroSensor"},
            "encoder": {"fmu": "Encoder"}},
        "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega", "body.omega_B -> gyro.omega",
                        {"from": "motor.i", "to": "gyro.load", "gain": 2.0}, "body.phi_rel -> encoder.phi"],
        "experiment": {"stop": seconds, "step": STEP},
        "algorithm": "jacobi",
        "record": {"variables": RECORD},
    }


class Fmu:
    """One instance through fmpy's FMU2Slave, with its value references by name."""

    def __init__(self, name, instance, start):
        path = fmu_path(name)
        model = read_model_description(path)
        self.refs = {v.name: v.valueReference for v in model.modelVariables}
        self.fmu = FMU2Slave(guid=model.guid, unzipDirectory=extract(path), instanceName=instance,
                             modelIdentifier=model.coSimulation.modelIdentifier)
        self.fmu.instantiate()
        for name, value in start.items():
            setter = {bool: self.fmu.setBoolean, int: self.fmu.setInteger, float: self.fmu.setReal}[type(value)]
            setter([self.refs[name]], [value])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def hand_loop(steps: int):
    """(seconds in the loop, recorded rows) of the minimal loop: at each point read the body,
    feed the motor, read it, feed the rest, read the sensors; then step all from the point."""
    motor = Fmu("DCMotor", "motor", {"n_motors": 2, "U": U})
    body = Fmu("ReactionWheelBody", "body", BODY_START)
    gyro, encoder = Fmu("GyroSensor", "gyro", {}), Fmu("Encoder", "encoder", {})
    try:
        body_out = [body.refs[n] for n in ("omega_B", "phi_rel", "omega_rel")]
        motor_in, motor_out = [motor.refs["omega"]], [motor.refs["tau"], motor.refs["i"]]
        body_in, gyro_in, encoder_in = [body.refs["tau"]], [gyro.refs["omega"], gyro.refs["load"]], [encoder.refs["phi"]]
        gyro_out, encoder_out = [gyro.refs["counts"]], [encoder.refs["count"]]
        rows, t = [], 0.0
        started = time.perf_counter()
        for k in range(steps + 1):
            omega_B, phi_rel, omega_rel = body.fmu.getReal(body_out)
            motor.fmu.setReal(motor_in, [omega_rel])
            tau, current = motor.fmu.getReal(motor_out)
            body.fmu.setReal(body_in, [tau])
            gyro.fmu.setReal(gyro_in, [omega_B, 2.0 * current])
            encoder.fmu.setReal(encoder_in, [phi_rel])
            rows.append((t, omega_B, phi_rel, omega_rel, tau, current, gyro.fmu.getInteger(gyro_out)[0],
                         encoder.fmu.getInteger(encoder_out)[0]))
            if k == steps:
                break
            for component in (motor, body, gyro, encoder):
                component.fmu.doStep(t, STEP)
            t = (k + 1) * STEP
        return time.perf_counter() - started, rows
    finally:
        for component in (motor, body, gyro, encoder):
            component.close()


def floor_loop(steps: int, timed: bool):
    """(seconds in the loop, seconds inside the FMU calls if ``timed``, recorded rows) of the
    hand loop's calls made straight into the FMU libraries, as the master makes them."""
    motor = Fmu("DCMotor", "motor", {"n_motors": 2, "U": U})
    body = Fmu("ReactionWheelBody", "body", BODY_START)
    gyro, encoder = Fmu("GyroSensor", "gyro", {}), Fmu("Encoder", "encoder", {})
    components = (motor, body, gyro, encoder)
    try:
        library = body.fmu.dll  # one library serves every pythonfmu FMU of a process
        get_real, set_real, get_integer, do_step = (library.fmi2GetReal, library.fmi2SetReal,
                                                    library.fmi2GetInteger, library.fmi2DoStep)

        def call_list(fmu, names, kind=ctypes.c_double):
            return (fmi2ValueReference * len(names))(*[fmu.refs[n] for n in names]), (kind * len(names))()

        (body_out, body_values), (motor_in, motor_inputs) = call_list(body, ["omega_B", "phi_rel", "omega_rel"]), \
            call_list(motor, ["omega"])
        (motor_out, motor_values), (body_in, body_inputs) = call_list(motor, ["tau", "i"]), call_list(body, ["tau"])
        (gyro_in, gyro_inputs), (encoder_in, encoder_inputs) = call_list(gyro, ["omega", "load"]), \
            call_list(encoder, ["phi"])
        (gyro_out, gyro_values), (encoder_out, encoder_values) = call_list(gyro, ["counts"], ctypes.c_int), \
            call_list(encoder, ["count"], ctypes.c_int)
        handles = [c.fmu.component for c in components]
        motor_h, body_h, gyro_h, encoder_h = handles
        rows, t, in_fmus, clock = [], 0.0, 0.0, time.perf_counter
        started = clock()
        for k in range(steps + 1):
            if timed:  # the same calls, each timed
                c = clock(); get_real(body_h, body_out, 3, body_values); in_fmus += clock() - c  # noqa: E702
                motor_inputs[0] = body_values[2]
                c = clock(); set_real(motor_h, motor_in, 1, motor_inputs); in_fmus += clock() - c  # noqa: E702
                c = clock(); get_real(motor_h, motor_out, 2, motor_values); in_fmus += clock() - c  # noqa: E702
                body_inputs[0] = motor_values[0]
                c = clock(); set_real(body_h, body_in, 1, body_inputs); in_fmus += clock() - c  # noqa: E702
                gyro_inputs[0], gyro_inputs[1] = body_values[0], 2.0 * motor_values[1]
                c = clock(); set_real(gyro_h, gyro_in, 2, gyro_inputs); in_fmus += clock() - c  # noqa: E702
                encoder_inputs[0] = body_values[1]
                c = clock(); set_real(encoder_h, encoder_in, 1, encoder_inputs); in_fmus += clock() - c  # noqa: E702
                c = clock(); get_integer(gyro_h, gyro_out, 1, gyro_values); in_fmus += clock() - c  # noqa: E702
                c = clock(); get_integer(encoder_h, encoder_out, 1, encoder_values); in_fmus += clock() - c  # noqa: E702
            else:
                get_real(body_h, body_out, 3, body_values)
                motor_inputs[0] = body_values[2]
                set_real(motor_h, motor_in, 1, motor_inputs)
                get_real(motor_h, motor_out, 2, motor_values)
                body_inputs[0] = motor_values[0]
                set_real(body_h, body_in, 1, body_inputs)
                gyro_inputs[0], gyro_inputs[1] = body_values[0], 2.0 * motor_values[1]
                set_real(gyro_h, gyro_in, 2, gyro_inputs)
                encoder_inputs[0] = body_values[1]
                set_real(encoder_h, encoder_in, 1, encoder_inputs)
                get_integer(gyro_h, gyro_out, 1, gyro_values)
                get_integer(encoder_h, encoder_out, 1, encoder_values)
            rows.append((t, *body_values, *motor_values, gyro_values[0], encoder_values[0]))
            if k == steps:
                break
            for handle in handles:
                if timed:
                    c = clock(); do_step(handle, t, STEP, 1); in_fmus += clock() - c  # noqa: E702
                else:
                    do_step(handle, t, STEP, 1)
            t = (k + 1) * STEP
        return clock() - started, in_fmus, rows
    finally:
        for component in components:
            component.close()


def closed_loop_hand_loop(steps: int):
    """(seconds in the loop, recorded rows) of balance_from_5deg by hand, Gauss-Seidel: at each
    point the controller's exchange (every 10th), the body's torque; then body, motor, gyro and
    encoder step one after the other, each fed by those before it, and the controller every 10th."""
    body = Fmu("ReactionWheelBody", "body", {"phi_B": 0.0873, "held": True, "tau_ext": 0.0, "v": 0.0, "alpha": 0.0,
                                             "alpha_dot": 0.0})
    motor = Fmu("DCMotor", "motor", {"n_motors": 2, "torque_law": 0})
    gyro, encoder = Fmu("GyroSensor", "gyro", {"seed": 3}), Fmu("Encoder", "encoder", {})
    controller = Fmu("BalanceController", "controller", {
        "sample_period": 0.01, "estimator": 1, "phi_B_initial": 0.0873, "K_omega_B": -0.6633, "K_phi_B": -8.9905,
        "K_omega_W": -0.0295, "voltage_law": 2, "tau_max": 0.684})
    components = (body, motor, gyro, encoder, controller)
    try:
        body_out = [body.refs[n] for n in ("phi_B", "omega_B", "omega_W", "omega_rel", "phi_rel")]
        estimates = [controller.refs[n] for n in ("U", "phi_B_hat", "omega_B_hat", "bias_hat")]
        held, body_tau, motor_u, motor_omega = [body.refs["held"]], [body.refs["tau"]], [motor.refs["U"]], \
            [motor.refs["omega"]]
        motor_out, gyro_in, gyro_out = [motor.refs["tau"], motor.refs["i"]], [gyro.refs["omega"], gyro.refs["load"]], \
            [gyro.refs["counts"]]
        encoder_in, encoder_out = [encoder.refs["phi"]], [encoder.refs["count"]]
        sensors, calibrating = [controller.refs["gyro_counts"], controller.refs["encoder_count"]], \
            [controller.refs["calibrating"]]
        phi_B, omega_B, omega_W, omega_rel, phi_rel = body.fmu.getReal(body_out)
        motor.fmu.setReal(motor_omega, [omega_rel])
        encoder.fmu.setReal(encoder_in, [phi_rel])
        counts, count = gyro.fmu.getInteger(gyro_out)[0], encoder.fmu.getInteger(encoder_out)[0]
        rows, t = [], 0.0
        started = time.perf_counter()
        for k in range(steps + 1):
            if k == 5000:  # the event at 5 s
                body.fmu.setBoolean(held, [False])
            if k % 10 == 0:
                controller.fmu.setInteger(sensors, [counts, count])
                u, phi_hat, omega_hat, bias_hat = controller.fmu.getReal(estimates)
                calibrating_now = controller.fmu.getBoolean(calibrating)[0]
                motor.fmu.setReal(motor_u, [u])
                tau, current = motor.fmu.getReal(motor_out)
            body.fmu.setReal(body_tau, [tau])
            rows.append((t, phi_B, omega_B, omega_W, tau, u, phi_hat, omega_hat, bias_hat, calibrating_now))
            if k == steps:
                break
            body.fmu.doStep(t, STEP)
            phi_B, omega_B, omega_W, omega_rel, phi_rel = body.fmu.getReal(body_out)
            motor.fmu.setReal(motor_omega, [omega_rel])
            motor.fmu.doStep(t, STEP)
            tau, current = motor.fmu.getReal(motor_out)
            gyro.fmu.setReal(gyro_in, [omega_B, 2.0 * current])
            gyro.fmu.doStep(t, STEP)
            counts = gyro.fmu.getInteger(gyro_out)[0]
            encoder.fmu.setReal(encoder_in, [phi_rel])
            encoder.fmu.doStep(t, STEP)
            count = encoder.fmu.getInteger(encoder_out)[0]
            if k % 10 == 0:
                controller.fmu.doStep(t, min(10, steps - k) * STEP)
            t = (k + 1) * STEP
        return time.perf_counter() - started, rows
    finally:
        for component in components:
            component.close()


def write_csv(path: Path, rows: list, record: list):
    header = ["time"] + record
    path.write_text(",".join(header) + "\n" + "".join(",".join(map(repr, row)) + "\n" for row in rows))


def whole_processes(seconds: float, rounds: int, closed_loop: bool):
    """Wall times of ``singletrack run`` and of a hand-loop process, interleaved."""
    import yaml
    from fmpy.util import read_csv
    times = {"master": [], "hand loop": []}
    record = CLOSED_LOOP_RECORD if closed_loop else RECORD
    with tempfile.TemporaryDirectory(prefix="hand_loop_") as scratch:
        scratch = Path(scratch)
        plant = CLOSED_LOOP if closed_loop else scratch / "plant.yaml"
        if not closed_loop:
            plant.write_text(yaml.safe_dump(scenario(seconds)))
        commands = {"master": [sys.executable, "-m", "singletrack.cli", "run", str(plant), "-o", str(scratch / "master"),
                               "--no-plots", "--stop-time", str(seconds)],
                    "hand loop": [sys.executable, __file__, "--hand-loop-into", str(scratch / "hand.csv"),
                                  "--seconds", str(seconds)] + (["--closed-loop"] if closed_loop else [])}
        for number in range(rounds + 1):  # round 0 builds and loads everything once, not counted
            for name in (("master", "hand loop") if number % 2 == 0 else ("hand loop", "master")):
                started = time.perf_counter()
                subprocess.run(commands[name], check=True, capture_output=True)
                if number:
                    times[name].append(time.perf_counter() - started)
        ours, theirs = read_csv(str(scratch / "master" / "result.csv")), read_csv(str(scratch / "hand.csv"))
        same = all(np.array_equal(ours[name], theirs[name]) for name in ["time"] + record)
    ratio = statistics.median(m / h for m, h in zip(times["master"], times["hand loop"]))
    what = f"{CLOSED_LOOP.name}, Gauss-Seidel" if closed_loop else "standard plant, Jacobi"
    print(f"{what}, {seconds:g} s at {STEP * 1e3:g} ms, whole processes writing CSVs, {rounds} rounds")
    print(f"  hand loop {statistics.median(times['hand loop']):.2f} s, singletrack run "
          f"{statistics.median(times['master']):.2f} s: {ratio:.2f}x; same numbers: {same}")


def count_calls(seconds: float):
    """The master's FMI calls per macro step on the plant, Jacobi and Gauss-Seidel (counted by
    wrapping the FMI functions FmuSlave hands the algorithm)."""
    import functools
    from cosim.slave import FmuSlave
    counts = {"calls": 0}

    def counted(function):
        @functools.wraps(function)
        def call(*args):
            counts["calls"] += 1
            return function(*args)
        return call

    calls, initialize = FmuSlave.calls, FmuSlave.initialize

    def counted_initialize(self, *args, **kwargs):
        initialize(self, *args, **kwargs)
        self.do_step = counted(self.do_step)
        return self

    FmuSlave.calls = lambda self, names, direction: [(counted(function), *rest)
                                                     for function, *rest in calls(self, names, direction)]
    FmuSlave.initialize = counted_initialize
    for algorithm in ("jacobi", "gauss-seidel"):
        counts["calls"] = 0
        steps = cosim.run({**scenario(seconds), "algorithm": algorithm}).summary["macro_steps"]
        print(f"  {algorithm}: {counts['calls'] / steps:.2f} FMI calls a macro step")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--processes", action="store_true", help="whole processes, writing CSVs")
    parser.add_argument("--count-calls", action="store_true", help="the master's FMI calls a macro step")
    parser.add_argument("--closed-loop", action="store_true", help=f"with --processes: {CLOSED_LOOP.name}")
    parser.add_argument("--hand-loop-into", type=Path, help=argparse.SUPPRESS)  # the hand-loop process's job
    args = parser.parse_args()
    steps = round(args.seconds / STEP)
    if args.hand_loop_into:
        if args.closed_loop:
            write_csv(args.hand_loop_into, closed_loop_hand_loop(steps)[1], CLOSED_LOOP_RECORD)
        else:
            write_csv(args.hand_loop_into, hand_loop(steps)[1], RECORD)
        return
    if args.processes:
        whole_processes(args.seconds, args.rounds, args.closed_loop)
        return
    if args.count_calls:
        count_calls(args.seconds)
        return
    times = {"hand loop": [], "floor": [], "master": [], "in FMU calls": []}
    same = True
    with cosim.prepare(scenario(args.seconds)) as prepared:
        for _ in range(args.rounds):
            results = prepared.run(progress=False)
            times["master"].append(results.summary["step_loop_time_s"])
            seconds, rows = hand_loop(steps)
            times["hand loop"].append(seconds)
            seconds, _, floor_rows = floor_loop(steps, timed=False)
            times["floor"].append(seconds)
            times["in FMU calls"].append(floor_loop(steps, timed=True)[1])
            ours = results.data
            for theirs in (np.array(rows), np.array(floor_rows)):
                same &= all(np.array_equal(ours[name], theirs[:, column + 1]) for column, name in enumerate(RECORD)) \
                    and np.array_equal(ours["time"], theirs[:, 0])

    def per_step(name):
        return 1e6 * statistics.median(times[name]) / steps

    def ratio(name, to):
        return statistics.median(a / b for a, b in zip(times[name], times[to]))

    own = statistics.median((m - f) / f for m, f in zip(times["master"], times["in FMU calls"]))
    print(f"standard plant, {steps} macro steps of {STEP * 1e3:g} ms, Jacobi, {args.rounds} rounds")
    print(f"  hand loop {per_step('hand loop'):.1f} us/step, floor loop {per_step('floor'):.1f}, master "
          f"{per_step('master'):.1f}: master / hand loop = {ratio('master', 'hand loop'):.2f}x, "
          f"master / floor loop = {ratio('master', 'floor'):.2f}x")
    print(f"  inside the FMU calls {per_step('in FMU calls'):.1f} us/step; the master's own time "
          f"{own:.0%} of it; same numbers: {same}")


if __name__ == "__main__":
    main()
