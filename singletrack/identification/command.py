"""``singletrack identify DATA.csv --model ...``: fit, report, and write a parameter file."""

import json
import math
from pathlib import Path

import numpy as np
import yaml

from cosim.errors import UserError
from cosim.plotting import plot_comparison
from cosim.result_folder import make_folder

from . import arx, convert, physical, steps
from .analysis import bode_figure, whiteness, whiteness_figure
from .arx import fit_percent
from .data import load_columns, load_hil, sample_period
from .greybox import COMPONENT, CONFIDENCE, FITTED, Experiment, defaults, fit
from .physical import motor_from_curves

MODELS = ("arx", "greybox", "pendulum", "motor-stall", "motor-no-load")
CURVES = ("s1", "s0", "c1", "c3")  # the motor curves' coefficients a parameter file may give the DC motor's constants by


def run_identify(args) -> int:
    if args.model not in MODELS:
        raise UserError(f"--model {args.model}: use one of {', '.join(MODELS)}")
    if args.criterion not in arx.PENALTIES:
        raise UserError(f"--criterion {args.criterion}: use one of {', '.join(arx.PENALTIES)}")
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


def given_parameters(args) -> dict:
    """Every parameter of the robot's model: our defaults (fmus.robot), then those of the
    ``--parameters`` files (a later file wins; the motor curves' s1 and c1 give the DC motor's
    constants once all are read), then each ``--set NAME=VALUE``."""
    found = {}
    for path in args.parameters or []:
        found.update(_from_file(path))
    curves = {name: found.pop(name) for name in CURVES if name in found}
    values = {**defaults(), **found}
    values.update(motor_from_curves(curves, values))
    for setting in args.set or []:
        name, _, text = setting.partition("=")
        if name not in COMPONENT:
            raise UserError(f"--set {setting}: {name!r} is no parameter of the model; use one of "
                            f"{', '.join(COMPONENT)}")
        try:
            values[name] = float(text)
        except ValueError:
            raise UserError(f"--set {setting}: write NAME=NUMBER, e.g. --set m_B=1.2") from None
        if not values[name] > 0:
            raise UserError(f"--set {setting}: the value must be > 0")
    return values


def _from_file(path) -> dict:
    """The model's parameters and the motor curves' coefficients in a parameter file (one
    ``identify`` writes, or a scenario's), of any component."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except OSError as error:
        raise UserError(f"--parameters {path}: cannot read it: {error.strerror}") from None
    except yaml.YAMLError as error:
        raise UserError(f"--parameters {path}: not YAML: {str(error).splitlines()[0]}") from None
    components = document.get("components") if isinstance(document, dict) else None
    if not isinstance(components, dict):
        raise UserError(f"--parameters {path}: no 'components' mapping; give a parameter file as "
                        f"singletrack identify writes it")
    found = {}
    for spec in components.values():
        for name, value in ((spec or {}).get("parameters") or {}).items() if isinstance(spec, dict) else ():
            if name in COMPONENT or name in CURVES:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                        not (math.isfinite(value) if name == "s0" else value >= 0 if name == "c3" else value > 0):
                    bound = {"s0": "", "c3": " >= 0"}.get(name, " > 0")
                    raise UserError(f"--parameters {path}: {name} = {value!r}: give a number{bound}")
                found[name] = float(value)
    if not found:
        raise UserError(f"--parameters {path}: none of the model's parameters ({', '.join(COMPONENT)}) nor a "
                        f"motor curve's ({', '.join(CURVES)}) in it")
    return found


def _arx(args, folder):
    _need(args, "input", "output-column")
    output = args.output_column
    data = load_columns(args.data, [args.input, output])
    t, u, y = data["time"], data[args.input], data[output]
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
        model = arx.estimate(u[:split], y[:split], na, nb, nk, period, offset=args.offset)
    else:
        model = arx.select(u[:split], y[:split], period, args.criterion, offset=args.offset)
    validation = slice(split, len(y))
    simulated = model.simulate(u[validation], y[validation])
    predicted = model.predict(u[validation], y[validation])
    fit_sim = arx.fit_percent(y[validation], simulated)
    fit_pred = arx.fit_percent(y[validation], predicted)
    plot_comparison(t[validation], {output: {"measured": y[validation] + y_mean,
                                             "ARX simulated": simulated + y_mean,
                                             "ARX one step ahead": predicted + y_mean}},
                    {}, folder / "arx_validation.png",
                    title=f"ARX({model.na},{model.nb},{model.nk}) on validation data: fit {fit_sim:.1f} % "
                          f"(simulated), {fit_pred:.1f} % (one step)")
    first = model.first()
    white = whiteness(y[validation][first:] - predicted[first:], u[validation][first:])
    whiteness_figure({output: white}, args.input, folder / "arx_resid.png",
                     f"ARX({model.na},{model.nb},{model.nk}): one-step prediction errors on validation data")
    outside = white.outside()
    result = {"model": "arx", "input": args.input, "output": output, "na": model.na, "nb": model.nb,
              "nk": model.nk, "a": model.a.tolist(), "b": model.b.tolist(), "c": model.offset,
              "sample_period": period,
              "input_mean": u_mean, "output_mean": y_mean,
              "fit_simulated_percent": fit_sim, "fit_one_step_percent": fit_pred,
              "chosen_by": "--orders" if args.orders else args.criterion,
              "criteria": {name: model.criterion(name, split) for name in arx.PENALTIES},
              "relative_loss": model.loss / model.output_variance, "noise_free": model.exact,
              "identification_samples": split,
              "validation_samples": len(y) - split,
              "residuals": {"band": white.band, "autocorrelation": white.autocorrelation.tolist(),
                            "cross_correlation": white.cross_correlation.tolist(), "outside_band": outside}}
    text = (f"ARX({model.na},{model.nb},{model.nk}) of {output} from {args.input}, T = {period:g} s\n"
            f"  a = {np.array2string(model.a, precision=6)}\n  b = {np.array2string(model.b, precision=6)}\n"
            + ("" if model.offset is None else f"  c = {model.offset:.6g}\n") +
            f"  validation fit: {fit_sim:.2f} % simulated, {fit_pred:.2f} % one step ahead\n"
            f"  {_whiteness_line({output: white}, args.input)}\n"
            f"  {_orders_line(model, args)}\n"
            f"  written {folder / 'arx.json'}, {folder / 'arx_validation.png'} and {folder / 'arx_resid.png'}")
    if args.physical:
        text += "\n" + _arx_physical(args, folder, model, result)
    (folder / "arx.json").write_text(json.dumps(result, indent=2) + "\n")
    return text


def _arx_physical(args, folder, model, result):
    """The ARX model as the hanging robot's physical parameters, and their Bode plots."""
    given = given_parameters(args)
    physical_values = convert.arx_to_physical(model, args.physical, given)
    result["physical"] = physical_values
    _write_parameters(folder, {"body": {k: v for k, v in physical_values.items() if k in convert.FITTED}})
    omega = convert.frequencies(model)
    responses = {  # column in bode.csv: (label in the figure, frequency response)
        "arx": (f"ARX({model.na},{model.nb},{model.nk})", convert.arx_response(model, omega)),
        "identified": ("physical model, identified", convert.physical_response(
            {**given, **physical_values}, args.physical, model.sample_period, omega)),
        "given": ("physical model, given values", convert.physical_response(given, args.physical,
                                                                             model.sample_period, omega))}
    unit = {"wheel-speed": "rad/(s V)", "gyro-counts": "count/V"}[args.physical]
    bode_figure(omega, dict(responses.values()), folder / "bode.png", f"{args.output_column} from {args.input}: "
                f"ARX against the discretised physical model (T = {model.sample_period:g} s)", unit)
    columns = ["omega"] + [f"{name}_{part}" for name in responses for part in ("magnitude", "phase_deg")]
    table = np.column_stack([omega] + [f(values) for _, values in responses.values()
                                       for f in (np.abs, lambda v: np.degrees(np.angle(v)))])
    np.savetxt(folder / "bode.csv", table, delimiter=",", header=",".join(columns), comments="")
    return ("  as the hanging robot's physical model (" + args.physical + "): " +
            ", ".join(f"{k} = {v:.5g}" for k, v in physical_values.items()) +
            f"\n  written {folder / 'parameters.yaml'}, {folder / 'bode.png'} and {folder / 'bode.csv'}")


def _orders_line(model, args) -> str:
    """Where the orders came from, and whether the data look noise-free."""
    chosen = "given by --orders" if args.orders else f"chosen by {args.criterion.upper()}"
    if not model.exact:
        return f"orders {chosen}"
    smallest = "" if args.orders else "; the smallest structure that does was chosen"
    return (f"orders {chosen}; the data look noise-free: the model reproduces them to round-off (loss "
            f"{model.loss / model.output_variance:.1e} of the output's variance){smallest}")


def _whiteness_line(analyses: dict, input_name: str) -> str:
    """How white the residuals are, in one line."""
    return "residuals outside the 99 % band: " + "; ".join(
        f"{name}: autocorrelation {100 * share['autocorrelation']:.0f} % of lags, cross-correlation with "
        f"{input_name} {100 * share['cross_correlation']:.0f} %"
        for name, share in ((name, analysis.outside()) for name, analysis in analyses.items()))


def _greybox(args, folder):
    """Output-error fit of body and motor to the voltage, gyro and tacho columns of the hanging
    experiment; with --validation, the fitted model against a second recording (the step)."""
    data, experiment = _recording(args)
    start, free = given_parameters(args), _free(args)
    with experiment:
        result = fit(experiment, start, free)
        steps = experiment.steps
    _write_parameters(folder, {
        **{component: {k: result.values[k] for k in result.standard_errors if COMPONENT[k] == component}
           for component in ("body", "motor")},
        "gyro": {"offset": result.gyro["offset"], "load_sensitivity": result.gyro["load"]}})
    signals = {"lean rate": "rate", "wheel angle to body": "angle"}
    plot_comparison(data["time"], {panel: {"sensor": result.measured[key], "fitted model": result.fitted[key]}
                                   for panel, key in signals.items()},
                    {"lean rate": "rad/s", "wheel angle to body": "rad"}, folder / "greybox_fit.png",
                    title="Grey-box fit: the sensors against the co-simulated model")
    analyses = {panel: whiteness(result.measured[key] - result.fitted[key], data["input"])
                for panel, key in signals.items()}
    whiteness_figure(analyses, data["input name"], folder / "greybox_resid.png", "Grey-box fit: output errors")
    fits = {panel: fit_percent(result.measured[key], result.fitted[key]) for panel, key in signals.items()}
    rows = [f"| {name} | {result.values[name]:.6g} | {error:.2g} | {low:.6g} .. {high:.6g} | "
            f"{result.naive_errors[name]:.2g} |"
            for name, error in result.standard_errors.items() for low, high in [result.intervals[name]]]
    given = [name for name in COMPONENT if name not in result.standard_errors]
    lines = [f"grey-box fit of {args.data}: {len(data['time'])} samples, co-simulated at {steps[0]:g} s and "
             f"{steps[1]:g} s (Richardson); {result.evaluations} evaluations; residual rms "
             f"{result.rms_residuals['rate']:.3g} rad/s (lean rate), {result.rms_residuals['angle']:.3g} rad "
             f"(wheel angle)",
             "| parameter | estimate | standard error | 95 % interval | white-residual error |",
             "| --- | --- | --- | --- | --- |", *rows,
             "given: " + ", ".join(f"{name} = {result.values[name]:.5g}" for name in given)]
    if result.fixed:
        lines.append("not identifiable from this data, kept at the given value: " + ", ".join(result.fixed))
    lines += [f"gyro (nuisance parameters): offset {result.gyro['offset']:.2f} counts, battery sag "
              f"{result.gyro['load']:.3g} counts per A of the motors' |current|",
              "fit (MATLAB's compare): " + ", ".join(f"{panel} {value:.1f} %" for panel, value in fits.items()),
              _whiteness_line(analyses, data["input name"]),
              f"written {folder / 'parameters.yaml'}, {folder / 'greybox_fit.png'} and {folder / 'greybox_resid.png'}"]
    if args.validation:
        lines.append(_step_validation(args, folder, result))
    return "\n".join(lines)


def _recording(args):
    """The grey box's data ({'time', 'input': the voltage by row, 'input name'}) and the
    experiment that reproduces it: of the --input, --gyro and --tacho columns, or with
    --hil of a HIL log, each sample at the moment it was taken and every command kept."""
    every = max(1, args.every)
    if args.hil and args.validation:
        raise UserError("--validation takes the simulated step's log (step_validation.yaml); leave out --hil there")
    if args.hil:
        log = load_hil(args.data, args.hil)
        rows = {key: values[::every] for key, values in log.items()}
        moments = {"voltage": log["command_time"], "rate": rows["gyro_time"], "angle": rows["tacho_time"]}
        experiment = Experiment(rows["time"], log["voltage"], rows["gyro"], rows["tacho"], moments=moments)
        return {"time": rows["time"], "input": rows["voltage"], "input name": f"{args.hil}.U_applied"}, experiment
    _need(args, "input")
    data = {k: v[::every] for k, v in load_columns(args.data, [args.input, args.gyro, args.tacho]).items()}
    experiment = Experiment(data["time"], data[args.input], data[args.gyro], data[args.tacho])
    return {"time": data["time"], "input": data[args.input], "input name": args.input}, experiment


def _free(args) -> list:
    if not args.fit:
        return list(FITTED)
    names = [name.strip() for name in args.fit.split(",") if name.strip()]
    for name in names:
        if name not in COMPONENT:
            raise UserError(f"--fit {args.fit}: {name!r} is no parameter of the model; use some of "
                            f"{', '.join(COMPONENT)}")
    return names


def _step_validation(args, folder, result):
    """The fitted model on the standing robot's step (Fig. 19): from rest upright, it falls.
    The gyro's offset is the mean of its counts at rest before the step, its battery sag
    the fit's."""
    data = load_columns(args.validation, [args.input, args.gyro, args.tacho])
    at_rest = data[args.input] == data[args.input][0]
    rest = int(np.argmin(at_rest)) if not at_rest.all() else len(at_rest)
    gyro = (float(np.mean(data[args.gyro][:max(1, rest)])), result.gyro["load"])
    with Experiment(data["time"], data[args.input], data[args.gyro], data[args.tacho], phi0=0.0,
                    ground_contact=True, gyro=gyro) as experiment:
        model, _, shift, _ = experiment.compare(result.values)
        fits = experiment.fit_percent(result.values)
    measured_rate = experiment.measured_rate(gyro, model["load"])
    plot_comparison(data["time"], {"lean rate": {"gyro": measured_rate, "identified model": model["rate"]},
                                   "wheel angle to body": {"tacho": experiment.angle,
                                                           "identified model": model["angle"] + shift}},
                    {"lean rate": "rad/s", "wheel angle to body": "rad"}, folder / "step_validation.png",
                    title="Validation on the 8 V step (Fig. 19)")
    return (f"validation on {args.validation}: fit {fits['rate']:.1f} % (lean rate), {fits['angle']:.1f} % "
            f"(wheel angle); written {folder / 'step_validation.png'}")


def _pendulum(args, folder):
    if args.hil:  # the gyro at the moments it was read; the free swing from its largest excursion on
        log = load_hil(args.data, args.hil)
        fit = physical.swing(*physical.free_part(log["gyro_time"], log["gyro"]))
    else:
        _need(args, "output-column")
        data = load_columns(args.data, [args.output_column])
        fit = physical.swing(data["time"], data[args.output_column])
    period = fit["period"]
    point_mass, pendulum = physical.centre_of_gravity(period, args.g, args.inertia, args.mass)
    parameters = {"l_1": pendulum if pendulum is not None else point_mass}
    _write_parameters(folder, {args.component or "body": parameters})
    spread = 2 * CONFIDENCE * fit["period_error"] / period  # l goes with 1/T^2: twice T's relative error
    lines = [f"undamped swing period {period:.5f} s +- {fit['period_error']:.5f} (damped "
             f"{fit['damped_period']:.5f} s, decay {fit['decay']:.4f} 1/s, residual rms {fit['rms_residual']:.2e})",
             f"  l by eq. 37 (point mass): {point_mass:.5f} m (95 %: {_within(point_mass, spread)})"]
    if pendulum is not None:
        lines.append(f"  l of the physical pendulum (J_B = {args.inertia} kg m2, m = {args.mass} kg): {pendulum:.5f} m "
                     f"(95 %: {_within(pendulum, spread)}, J_B and m taken as exact)")
    lines.append(f"  written {folder / 'parameters.yaml'}")
    return "\n".join(lines)


def _within(value: float, relative: float) -> str:
    """The interval value (1 +- relative), in m."""
    return f"{value * (1 - relative):.5f} .. {value * (1 + relative):.5f} m"


def _stall(args, folder):
    formula = "stall curve U = c3 tau^3 + c1 tau"
    if not args.hil:
        return _motor_curve(args, folder, physical.stall_curve, formula)
    log = load_hil(args.data, args.hil)
    wheel_inertia = given_parameters(args)["J_W"]
    torque, voltage = steps.stall_points(steps.spin_ups(log, args.data), wheel_inertia)
    points = ", ".join(f"{u:.2f} V: {t:.4f} N m" for u, t in zip(voltage, torque))
    return _motor_curve(args, folder, physical.stall_curve, formula, torque, voltage,
                        f"  each step's starting acceleration times J_W = {wheel_inertia:.5g} kg m2 (--set J_W=... "
                        f"or --parameters; the torques scale with it), per motor: {points}\n"
                        f"  c3 not written: a first-order spin-up smooths the driver's drop over (README)", ("c1",))


def _no_load(args, folder):
    formula = "no-load speed omega = s1 U - s0"
    if not args.hil:
        return _motor_curve(args, folder, physical.no_load_speed, formula)
    log = load_hil(args.data, args.hil)
    voltage, speed = steps.no_load_points(steps.spin_ups(log, args.data))
    points = ", ".join(f"{u:.2f} V: {w:.2f} rad/s" for u, w in zip(voltage, speed))
    return _motor_curve(args, folder, physical.no_load_speed, formula, voltage, speed,
                        f"  the speed each step's spin-up tends to: {points}")


def _motor_curve(args, folder, fit_curve, formula, x=None, y=None, how=None, written=None):
    """Fit a motor curve to ``x`` and ``y`` (default: the input and output columns); write
    (those ``written``, default all) and report its coefficients."""
    if x is None:
        _need(args, "input", "output-column")
        data = load_columns(args.data, [args.input, args.output_column], time_column=None)
        x, y = data[args.input], data[args.output_column]
    fit = fit_curve(x, y)
    _write_parameters(folder, {args.component or "motor": {k: v.value for k, v in fit.items() if k in (written or fit)}})
    figures = ", ".join(f"{name} = {e.value:.4f} +- {e.standard_error:.4f}" for name, e in fit.items())
    return "\n".join([f"{formula}: {figures}", *([how] if how else []), f"  written {folder / 'parameters.yaml'}"])


def _write_parameters(folder, components: dict):
    """A parameter file scenarios include: {component: {parameter: value}}, empty ones left out."""
    document = {"components": {name: {"parameters": {k: float(v) for k, v in parameters.items()}}
                               for name, parameters in components.items() if parameters}}
    (folder / "parameters.yaml").write_text("# written by singletrack identify\n" + yaml.safe_dump(document))
