"""``singletrack design``: print a state-feedback design and write its gains for a scenario."""

import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial
from pathlib import Path

import numpy as np
import yaml

import cosim
from cosim.errors import UserError
from cosim.observers import Progress
from cosim.scenario import load_scenario
from . import models
from .lqr import DesignError, design, design_planar

#: State names of each model, in the order of K (the controller FMU's parameter names follow).
STATE_NAMES = {"reaction-wheel": ["omega_B", "phi_B", "omega_W"],
               "reaction-wheel-motor": ["omega_B", "phi_B", "omega_W"],
               "gyroscopic": ["omega_B", "phi_B", "phi_G"],
               "planar": ["omega_B", "phi_B", "omega_W", "alpha"]}
DEFAULT_Q = {"reaction-wheel": [1.0, 100.0, 0.01], "reaction-wheel-motor": [1.0, 100.0, 0.01],
             "gyroscopic": [1.0, 100.0, 1.0],
             "planar": [1.0, 100.0, 0.01]}


def parse_matrix(text: str, option: str):
    """'1,2,3' (a vector or diagonal) or '1 0; 0 2' (rows separated by ';'), as MATLAB writes them."""
    try:
        rows = [[complex(x) if "j" in x else float(x) for x in row.replace(",", " ").split()]
                for row in text.split(";") if row.strip()]
    except ValueError:
        raise UserError(f"{option} {text}: write numbers, e.g. '1,100,0.01' or '1 0; 0 2'") from None
    if not rows or any(len(r) != len(rows[0]) for r in rows):
        raise UserError(f"{option} {text}: every row needs the same number of values")
    return np.array(rows[0] if len(rows) == 1 else rows)


def body_parameters(source: str | None) -> tuple[str, dict]:
    """The model name and parameters: a model name, or a scenario whose body (and gimbal, and
    motor's constants) give them."""
    if source is None or source in models.MODELS:
        return source or "reaction-wheel", {}
    path = Path(source)
    if not path.suffix in (".yaml", ".yml"):
        raise UserError(f"'{source}': give a model ({', '.join(models.MODELS)}) or a scenario file")
    scenario = load_scenario(path)
    values, model = {}, "reaction-wheel"
    for component in scenario.components.values():
        if component.fmu in ("ReactionWheelBody", "GyroGimbal"):
            values.update({k: v for k, v in component.parameters.items() if isinstance(v, float)})
        if component.fmu == "DCMotor":
            values.update({k: v for k, v in component.parameters.items() if k in models.MOTORS})
        if component.fmu == "GyroGimbal":
            model = "gyroscopic"
    return model, values


def measured_input_delay(path: Path) -> float:
    """The median command delay a hardware run measured (its summary.json's real-time figures)."""
    summary = path / "summary.json" if path.is_dir() else path
    try:
        components = json.loads(summary.read_text())["real_time"]["components"]
    except (OSError, ValueError, KeyError, TypeError):
        raise UserError(f"--input-delay-from {path}: no real-time figures in {summary}; give the summary.json "
                        f"of a run with the robot or the twin") from None
    delays = [figures["command_delay_median_ms"] for figures in components.values()
              if "command_delay_median_ms" in figures]
    if not delays:
        raise UserError(f"--input-delay-from {path}: {summary} has no measured command delay (a run with "
                        f"NXTRobot gives one)")
    return max(delays) / 1000.0


def run_design(args) -> int:
    try:
        return _design(args)
    except DesignError as error:  # the option's name in place of the argument's
        if error.argument is None:
            raise
        value = f" {error.value:g}" if error.value is not None else ""
        raise UserError(f"--{error.argument.replace('_', '-')}{value}: {error.reason}") from None


def _design(args) -> int:
    delay = measured_input_delay(args.input_delay_from) if args.input_delay_from else args.input_delay
    if args.thesis:
        name, system = "reaction-wheel", models.thesis_reaction_wheel()
        result = design(system, gain=models.THESIS_GAIN, sample_period=args.sample_period, input_delay=delay)
    else:
        name, overrides = body_parameters(args.model)
        system = models.model(name, models.parameters(overrides), args.speed)
        Q = parse_matrix(args.Q, "--Q") if args.Q else np.array(DEFAULT_Q[name])
        R = parse_matrix(args.R, "--R") if args.R else np.array([1.0])
        poles = parse_matrix(args.poles, "--poles") if args.poles else None
        gain = parse_matrix(args.gain, "--gain") if args.gain else None
        if name == "planar":
            p = models.parameters(overrides)
            lean_per_alpha = args.speed ** 2 / (p["g"] * p["a"])
            result = design_planar(system, lean_per_alpha, Q=Q[:3] if Q.ndim == 1 else Q[:3, :3], R=R,
                                   poles=poles, sample_period=args.sample_period, input_delay=delay)
        else:
            result = design(system, Q=Q, R=R, poles=poles, gain=gain, sample_period=args.sample_period,
                            input_delay=delay)
    if args.output:
        write_gains(args.output, args.component, STATE_NAMES[name], result)
    if args.json:
        print(json.dumps(result.as_json()))
    else:
        print(report(name, result))
    return 0


def write_gains(path: Path, component: str, states: list, result) -> None:
    """A parameter file a scenario includes: the discrete gain and its sample period."""
    gains = {f"K_{state}": float(k) for state, k in zip(states, result.K_discrete.ravel())}
    if result.input_delay:
        gains.update(K_u_previous=result.K_u_previous, input_delay=result.input_delay)
    document = {"components": {component: {"parameters": {**gains, "sample_period": result.sample_period}}}}
    try:
        path.write_text(f"# written by singletrack design ({result.method})\n" + yaml.safe_dump(document))
    except OSError as error:
        raise UserError(f"cannot write {path}: {error.strerror}") from None


def report(name: str, result) -> str:
    np.set_printoptions(precision=4, suppress=False, linewidth=100)
    discrete = f"K (discrete, ZOH): {result.K_discrete.ravel()}"
    if result.input_delay:
        discrete = (f"K (discrete, ZOH, input delay {result.input_delay:g} s): {result.K_discrete.ravel()}, "
                    f"K_u_previous {result.K_u_previous:.4f}")
    lines = [f"model: {name} ({result.method}, sample period {result.sample_period:g} s)",
             f"A =\n{result.A}", f"B =\n{result.B}",
             f"open-loop poles: {_poles(result.open_loop_poles)}",
             f"controllability rank: {result.controllability_rank} of {result.A.shape[0]}",
             f"K (continuous, u = -K x): {result.K.ravel()}", discrete,
             f"closed-loop poles (continuous): {_poles(result.closed_loop_poles)}",
             f"closed-loop poles (discrete): {_poles(result.closed_loop_poles_discrete)}"]
    if result.input_delay:
        lines += [f"  largest |z| {_radius(result.closed_loop_poles_discrete)}",
                  f"delay-blind gain (this design without the delay) under the delay: "
                  f"{_poles(result.blind_poles_discrete)}",
                  f"  largest |z| {_radius(result.blind_poles_discrete)}"]
    return "\n".join(lines)


def _radius(poles) -> str:
    radius = float(np.max(np.abs(poles)))
    return f"{radius:.4f} ({'stable' if radius < 1.0 else 'unstable'})"


def _poles(values):
    return ", ".join(f"{v.real:.4f}" if abs(v.imag) < 1e-12 else f"{v.real:.4f}{v.imag:+.4f}j"
                     for v in sorted(values, key=lambda v: v.real))


def run_roa(args) -> int:
    """``singletrack roa``: the maximal recoverable lean per saturation model."""
    from .roa import SATURATIONS, closed_loop, max_recoverable
    if args.saturation and args.saturation not in SATURATIONS:
        raise UserError(f"--saturation {args.saturation}: use one of {', '.join(SATURATIONS)}")
    if args.thesis == bool(args.gain):
        raise UserError("roa: give the gain, --thesis (eq. 52's) or --gain=K_omega_B,K_phi_B,K_omega_W "
                        "(for u = -K x, e.g. from singletrack design)")
    if args.thesis:
        gain = models.THESIS_GAIN
    else:
        gain = parse_matrix(args.gain, "--gain").ravel()
        if gain.size != 3:
            raise UserError(f"--gain {args.gain}: give 3 gains (omega_B, phi_B, omega_W), not {gain.size}")
    _, body = body_parameters(args.model)
    saturations = [args.saturation] if args.saturation else list(SATURATIONS)
    search = partial(max_recoverable, gain, tolerance=args.tolerance, motors=args.motors, body=body)
    for saturation in saturations:  # the FMUs built here, once, before the workers need them
        cosim.prepare(closed_loop(gain, saturation, motors=args.motors, body=body)).close()
    angles = _on_every_core(search, saturations, "saturations searched")
    results = [{"max_angle_rad": angle, "max_angle_deg": float(np.degrees(angle)), "saturation": saturation,
                "gain": [float(k) for k in gain], "motors": args.motors}
               for saturation, angle in zip(saturations, angles)]
    if args.json:
        print(json.dumps(results[0] if len(results) == 1 else results))
    else:
        for result in results:
            print(f"{result['saturation']:<9} max recoverable lean {result['max_angle_rad']:.4f} rad "
                  f"({result['max_angle_deg']:.2f} deg), {args.motors} motor(s), K = {result['gain']}")
    return 0


def _on_every_core(function, items: list, unit: str) -> list:
    """``function`` of each item, in worker processes (one a core) when there are several;
    a progress bar counts the items done (``unit``)."""
    workers = min(len(items), os.cpu_count() or 1)
    bar = Progress(len(items), unit=unit)
    try:
        if workers < 2:
            results = []
            for item in items:
                results.append(function(item))
                bar.update(len(results))
            return results
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(function, item) for item in items]
            for done, _ in enumerate(as_completed(futures), 1):
                bar.update(done)
            return [future.result() for future in futures]
    finally:
        bar.close()


def run_study(args) -> int:
    """``singletrack study wheel-position``: thesis Fig. 5."""
    from .studies import wheel_position, write_wheel_position
    try:
        start, stop, step = (float(x) for x in args.l2.split(":"))
    except ValueError:
        raise UserError(f"--l2 {args.l2}: write START:STOP:STEP in metres, e.g. -0.05:0.15:0.02") from None
    if not step > 0 or stop < start:
        raise UserError(f"--l2 {args.l2}: the step must be positive and STOP >= START")
    values = np.arange(start, stop + step / 2, step)
    bar = Progress(len(values), unit="heights")
    rows = wheel_position(values, progress=bar.update)
    bar.close()
    table, figure = write_wheel_position(rows, args.output)
    for row in rows:
        print(f"l_2 = {row['l_2']:+.3f} m  J_B = {row['J_B']:.4f} kg m2  peak torque {row['peak_torque']:.3f} N m")
    print(f"written {table} and {figure}")
    return 0
