"""``singletrack identify DATA.csv --model ...``: fit, report, and write a parameter file."""

import json
from pathlib import Path

import numpy as np
import yaml

from cosim.errors import UserError
from cosim.plotting import plot_comparison
from cosim.result_folder import make_folder
from fmus.robot import BODY

from . import arx, physical
from .data import load_columns, sample_period

MODELS = ("arx", "greybox", "pendulum", "motor-stall", "motor-no-load")

#: Where fits start: the robot's parameters (l is l_1, the wheel at the centre of mass).
INITIAL = {**{k: BODY[k] for k in ("J_B", "J_W", "k_B", "k_W")}, "l": BODY["l_1"]}


def run_identify(args) -> int:
    if args.model not in MODELS:
        raise UserError(f"--model {args.model}: use one of {', '.join(MODELS)}")
    data = Path(args.data).resolve()  # its folder named too: every run's file is result.csv
    folder = args.output_dir or Path("results") / f"identify_{data.parent.name}_{data.stem}_{args.model}"
    make_folder(folder)
    report = {"arx": _arx, "greybox": _greybox, "pendulum": _pendulum, "motor-stall": _stall,
              "motor-no-load": _no_load}[args.model]
    text = report(args, folder)
    (folder / "report.md").write_text(text + "\n")
    print(text)
    return 0


def _need(args, *options):
    for option in options:
        if not getattr(args, option.replace("-", "_")):
            raise UserError(f"--model {args.model} needs --{option} (a column of {args.data})")


def _arx(args, folder):
    _need(args, "input", "output")
    data = load_columns(args.data, [args.input, args.output])
    t, u, y = data["time"], data[args.input], data[args.output]
    every = max(1, args.every)
    t, u, y = t[::every], u[::every], y[::every]
    split = int(len(y) * args.split)
    if not 0 < split < len(y):
        raise UserError(f"--split {args.split}: give the identification share, between 0 and 1")
    period = sample_period(t)
    u_mean, y_mean = u[:split].mean(), y[:split].mean()  # ARX models deviations (MATLAB: detrend)
    u, y = u - u_mean, y - y_mean
    if args.orders:
        try:
            na, nb, nk = (int(v) for v in args.orders.split(","))
        except ValueError:
            raise UserError(f"--orders {args.orders}: write na,nb,nk, e.g. 2,2,1") from None
        model = arx.estimate(u[:split], y[:split], na, nb, nk, period)
    else:
        model = arx.select(u[:split], y[:split], period)
    validation = slice(split, len(y))
    simulated = model.simulate(u[validation], y[validation])
    predicted = model.predict(u[validation], y[validation])
    fit_sim = arx.fit_percent(y[validation], simulated)
    fit_pred = arx.fit_percent(y[validation], predicted)
    plot_comparison(t[validation], {args.output: {"measured": y[validation] + y_mean,
                                                  "ARX simulated": simulated + y_mean,
                                                  "ARX one step ahead": predicted + y_mean}},
                    {}, folder / "arx_validation.png",
                 title=f"ARX({model.na},{model.nb},{model.nk}) on validation data: fit {fit_sim:.1f} % "
                       f"(simulated), {fit_pred:.1f} % (one step)")
    result = {"model": "arx", "input": args.input, "output": args.output, "na": model.na, "nb": model.nb,
              "nk": model.nk, "a": model.a.tolist(), "b": model.b.tolist(), "sample_period": period,
              "input_mean": u_mean, "output_mean": y_mean,
              "fit_simulated_percent": fit_sim, "fit_one_step_percent": fit_pred,
              "aic": model.aic(split), "identification_samples": split,
              "validation_samples": len(y) - split}
    text = (f"ARX({model.na},{model.nb},{model.nk}) of {args.output} from {args.input}, T = {period:g} s\n"
            f"  a = {np.array2string(model.a, precision=6)}\n  b = {np.array2string(model.b, precision=6)}\n"
            f"  validation fit: {fit_sim:.2f} % simulated, {fit_pred:.2f} % one step ahead\n"
            f"  written {folder / 'arx.json'} and {folder / 'arx_validation.png'}")
    if args.physical:
        from .convert import arx_to_physical
        physical_values = arx_to_physical(model, args.physical, {k: INITIAL[k] for k in ("J_B", "J_W", "k_B", "l")})
        result["physical"] = physical_values
        _write_parameters(folder, args.component, {("l_1" if k == "l" else k): v for k, v in physical_values.items()
                                                   if k != "relative_misfit"})
        text += ("\n  as the hanging robot's physical model (" + args.physical + "): " +
                 ", ".join(f"{k} = {v:.5g}" for k, v in physical_values.items()) +
                 f"\n  written {folder / 'parameters.yaml'}")
    (folder / "arx.json").write_text(json.dumps(result, indent=2) + "\n")
    return text


def _greybox(args, folder):
    """Output-error fit of body and motor to the voltage, gyro and tacho columns of the hanging
    experiment; with --validation, the fitted model against a second recording (the step)."""
    from .greybox import NAMES, Experiment, fit
    _need(args, "input")
    gyro, tacho = args.output or "gyro.counts", args.tacho
    every = max(1, args.every)
    data = {k: v[::every] for k, v in load_columns(args.data, [args.input, gyro, tacho]).items()}
    initial = {name: INITIAL[name] for name in NAMES}
    with Experiment(data["time"], data[args.input], data[gyro], data[tacho]) as experiment:
        result = fit(experiment, initial)
    parameters = {("l_1" if name == "l" else name): result.values[name] for name in NAMES}
    _write_parameters(folder, args.component, parameters)
    plot_comparison(data["time"],
                    {"lean rate": {"gyro": result.measured["rate"], "fitted model": result.fitted["rate"]},
                     "wheel angle to body": {"tacho": result.measured["angle"], "fitted model": result.fitted["angle"]}},
                    {"lean rate": "rad/s", "wheel angle to body": "rad"}, folder / "greybox_fit.png",
                    title="Grey-box fit: the sensors against the co-simulated model")
    rows = [f"| {name} | {result.values[name]:.6g} | "
            f"{'not identifiable from this data: kept at its initial value' if name in result.fixed else format(result.standard_errors[name], '.2g')} |"
            for name in NAMES]
    lines = [f"grey-box fit of {args.data} ({result.evaluations} co-simulations, residual rms "
             f"{result.rms_residual:.3g} of the signals' spread)", "| parameter | estimate | standard error |",
             "| --- | --- | --- |", *rows, f"written {folder / 'parameters.yaml'} and {folder / 'greybox_fit.png'}"]
    if args.validation:
        lines.append(_step_validation(args, folder, result.values, gyro, tacho))
    return "\n".join(lines)


def _step_validation(args, folder, values, gyro, tacho):
    """The fitted model on the standing robot's step (Fig. 19): from rest upright, it falls."""
    from .greybox import Experiment
    data = load_columns(args.validation, [args.input, gyro, tacho])
    at_rest = data[args.input] == data[args.input][0]
    offset = float(np.mean(data[gyro][: max(1, int(np.argmin(at_rest)) if not at_rest.all() else len(at_rest))]))
    with Experiment(data["time"], data[args.input], data[gyro], data[tacho], phi0=0.0, ground_contact=True,
                    offset=offset) as experiment:
        rate, angle = experiment.simulate(values)
        fits = experiment.fit_percent(values)
    plot_comparison(data["time"], {"lean rate": {"gyro": experiment.rate, "identified model": rate},
                                   "wheel angle to body": {"tacho": experiment.angle, "identified model": angle}},
                    {"lean rate": "rad/s", "wheel angle to body": "rad"}, folder / "step_validation.png",
                    title="Validation on the 8 V step (Fig. 19)")
    return (f"validation on {args.validation}: fit {fits['rate']:.1f} % (lean rate), {fits['angle']:.1f} % "
            f"(wheel angle); written {folder / 'step_validation.png'}")


def _pendulum(args, folder):
    _need(args, "output")
    data = load_columns(args.data, [args.output])
    fit = physical.swing(data["time"], data[args.output])
    period = fit["period"]
    point_mass, pendulum = physical.centre_of_gravity(period, args.g, args.inertia, args.mass)
    parameters = {"l_1": pendulum if pendulum is not None else point_mass}
    _write_parameters(folder, args.component, parameters)
    lines = [f"undamped swing period {period:.5f} s (damped {fit['damped_period']:.5f} s, decay "
             f"{fit['decay']:.4f} 1/s, residual rms {fit['rms_residual']:.2e})",
             f"  l by eq. 37 (point mass): {point_mass:.5f} m"]
    if pendulum is not None:
        lines.append(f"  l of the physical pendulum (J_B = {args.inertia} kg m2, m = {args.mass} kg): {pendulum:.5f} m")
    lines.append(f"  written {folder / 'parameters.yaml'}")
    return "\n".join(lines)


def _stall(args, folder):
    return _motor_curve(args, folder, physical.stall_curve, "stall curve U = c3 tau^3 + c1 tau")


def _no_load(args, folder):
    return _motor_curve(args, folder, physical.no_load_speed, "no-load speed omega = s1 U - s0")


def _motor_curve(args, folder, fit_curve, formula):
    """Fit a motor curve to the input and output columns; write and report its coefficients."""
    _need(args, "input", "output")
    data = load_columns(args.data, [args.input, args.output], time_column=None)
    fit = fit_curve(data[args.input], data[args.output])
    _write_parameters(folder, args.component, {k: v.value for k, v in fit.items()})
    figures = ", ".join(f"{name} = {e.value:.4f} +- {e.standard_error:.4f}" for name, e in fit.items())
    return f"{formula}: {figures}\n  written {folder / 'parameters.yaml'}"


def _write_parameters(folder, component, parameters):
    document = {"components": {component: {"parameters": {k: float(v) for k, v in parameters.items()}}}}
    (folder / "parameters.yaml").write_text("# written by singletrack identify\n" + yaml.safe_dump(document))
