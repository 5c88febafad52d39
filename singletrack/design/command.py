"""``singletrack design`` (the report, and the folder with the gains a scenario includes),
``singletrack roa`` and ``singletrack study``."""

import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial
from pathlib import Path

import numpy as np

import cosim
from cosim.errors import UserError
from cosim.observers import Progress
from cosim.result_folder import make_folder
from cosim.scenario import load_scenario
from . import models, report
from .analysis import analyse
from .lqr import DesignError, design, design_planar

#: The LQR state weights when --Q is not given (the states in the model's order).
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
        name, p = "reaction-wheel", models.parameters(thesis=True)
        result = design(models.thesis_reaction_wheel(), gain=models.THESIS_GAIN, sample_period=args.sample_period,
                        input_delay=delay)
    else:
        name, overrides = body_parameters(args.model)
        p = models.parameters(overrides)
        system = models.model(name, p, args.speed)
        Q = parse_matrix(args.Q, "--Q") if args.Q else np.array(DEFAULT_Q[name])
        R = parse_matrix(args.R, "--R") if args.R else np.array([1.0])
        poles = parse_matrix(args.poles, "--poles") if args.poles else None
        gain = parse_matrix(args.gain, "--gain") if args.gain else None
        if name == "planar":
            lean_per_alpha = args.speed ** 2 / (p["g"] * p["a"])
            result = design_planar(system, lean_per_alpha, Q=Q[:3] if Q.ndim == 1 else Q[:3, :3], R=R,
                                   poles=poles, sample_period=args.sample_period, input_delay=delay)
        else:
            result = design(system, Q=Q, R=R, poles=poles, gain=gain, sample_period=args.sample_period,
                            input_delay=delay)
    document = analyse(name, result, p)
    # the report first: on the screen even when the folder cannot be written
    print(json.dumps(document) if args.json else report.text(document).rstrip("\n"), flush=True)
    folder = args.output or Path("results") / f"design_{output_name(args)}"
    files = report.write_folder(folder, document, gains_file(args.component, result))
    if not args.json:
        print(f"written to {folder}: {', '.join(file.name for file in files)}")
    return 0


def output_name(args) -> str:
    """The default folder's name: the model's, the scenario's, or ``thesis``."""
    if args.thesis:
        return "thesis"
    return Path(args.model).stem if args.model else "reaction-wheel"


def gains_file(component: str, result) -> dict:
    """The parameter file a scenario includes: the discrete gain (K_<state>, with an input
    delay K_u_previous and the delay) and its sample period."""
    labels = result.discrete_system.state_labels
    gains = {f"K_{state}": float(k) for state, k in zip(labels, result.discrete.K.ravel())}
    if result.input_delay:
        gains["input_delay"] = result.input_delay
    return {"components": {component: {"parameters": {**gains, "sample_period": result.sample_period}}}}


def run_roa(args) -> int:
    """``singletrack roa``: the maximal recoverable lean per saturation model, and with
    ``--portrait`` the phase portrait with the recoverable set's edges (written into ``-o DIR``)."""
    from . import roa_portrait
    from .roa import SATURATIONS, closed_loop, edge, neutral_lean, static_bound
    if args.saturation and args.saturation not in SATURATIONS:
        raise UserError(f"--saturation {args.saturation}: use one of {', '.join(SATURATIONS)}")
    if args.thesis == bool(args.gain):
        raise UserError("roa: give the gain, --thesis (eq. 52's) or --gain=K_omega_B,K_phi_B,K_omega_W "
                        "(for u = -K x, e.g. from singletrack design)")
    if args.rates < 2 or not args.max_rate > 0:
        raise UserError(f"--rates {args.rates} --max-rate {args.max_rate:g}: give at least 2 lean rates and a "
                        f"positive largest rate, rad/s (e.g. --rates 9 --max-rate 3)")
    if args.thesis:
        gain = models.THESIS_GAIN
    else:
        gain = parse_matrix(args.gain, "--gain").ravel()
        if gain.size != 3:
            raise UserError(f"--gain {args.gain}: give 3 gains (omega_B, phi_B, omega_W), not {gain.size}")
    _, body = body_parameters(args.model)
    if args.portrait:
        make_folder(args.output)  # before a minute of searching, not after
    saturations = [args.saturation] if args.saturation else list(SATURATIONS)
    rates = roa_portrait.lean_rates(args.max_rate, args.rates)
    for saturation in saturations:  # the FMUs built here, once, before the workers need them
        cosim.prepare(closed_loop(gain, saturation, motors=args.motors, body=body)).close()
    search = partial(edge, gain, motors=args.motors, body=body)
    from_rest = _on_every_core(search, [{"saturation": s, "tolerance": args.tolerance} for s in saturations],
                               "saturations searched")
    results = [{"max_angle_rad": found["lean"], "max_angle_deg": float(np.degrees(found["lean"])),
                "saturation": saturation, "gain": [float(k) for k in gain], "motors": args.motors}
               for saturation, found in zip(saturations, from_rest)]
    # the figures first: on the screen before the portrait, and even when the folder cannot be written
    if args.json:
        print(json.dumps(results[0] if len(results) == 1 else results), flush=True)
    else:
        print(roa_portrait.from_rest_text(results), flush=True)
    if not args.portrait:
        return 0
    # each edge guessed from the lean from rest: the band of recoverable leans follows the neutral lean
    edges = [{"saturation": result["saturation"], "rate": rate, "side": side, "tolerance": args.boundary_tolerance,
              "guess": neutral_lean(gain, rate) + side * result["max_angle_rad"]}
             for result in results for rate in rates for side in (1, -1)]
    found = {(e["saturation"], e["rate"], e["side"]): f
             for e, f in zip(edges, _on_every_core(search, edges, "edges searched"))}
    document = roa_portrait.document(results, found, rates, args.boundary_tolerance, static_bound(args.motors, body))
    files = roa_portrait.write_folder(args.output, document)
    if not args.json:
        print(f"written to {args.output}: {', '.join(file.name for file in files)}")
    return 0


def _on_every_core(function, items: list[dict], unit: str) -> list:
    """``function(**item)`` of each item, in worker processes (one a core) when there are
    several; a progress bar counts the items done (``unit``)."""
    workers = min(len(items), os.cpu_count() or 1)
    bar = Progress(len(items), unit=unit)
    try:
        if workers < 2:
            results = []
            for item in items:
                results.append(function(**item))
                bar.update(len(results))
            return results
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(function, **item) for item in items]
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
