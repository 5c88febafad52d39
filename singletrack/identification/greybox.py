"""Grey-box estimation: physical parameters by output-error fitting of the co-simulated
robot (body and motor FMUs) to a recorded log of motor voltage, gyro counts and tacho count,
with scipy's least_squares. The same co-simulation then checks the estimate on a second
recording (the 8 V step, Fig. 19).

- What is fitted and what is given: by default J_B, J_W, k_B, k_W and l_1; the masses and
  the motor (k_e, k_t, R, L) are given (our model's values unless the caller gives others,
  e.g. from the motor's own identification). Any of them may be fitted instead; two the
  data cannot tell apart (only a combination of them moves the signals) are refused. One
  the data cannot see at all (doubling it moves the signals by less than :data:`VISIBLE` of
  their spread) keeps its given value and is reported so.
- The sensors as a real robot has them: the tacho counts from 0 at the first sample (the
  model's wheel angle is taken relative to its start, and the count's sub-degree start is
  a constant the fit removes); the gyro's offset and its battery sag (counts per ampere of
  the motors' summed |current|) are nuisance parameters, solved by linear least squares at
  every evaluation (variable projection), so the Jacobian and the intervals account for them.
- The coupling error: the co-simulation's motor and body exchange torque and speed once a
  communication step, an error of first order in the step (3.7 % in J_B at 5 ms). Each
  evaluation runs at the step h and h/2 and takes 2 y(h/2) - y(h) (Richardson), second
  order, so a fit at the data's own period (or ``--every n`` of it) is not biased by it
  (across the ground contact, an event, the h/2 run's value).
- Weights: a first fit in the signals' spreads finds each signal's residual rms; the fit
  then goes on with each signal in its own (the tacho, far more precise than the gyro,
  counts for what it holds).
- Intervals: the residuals of a real log are not white (the gyro drifts), so the covariance
  is the sandwich (J'J)^-1 J' S J (J'J)^-1, S the residuals' covariance from an
  autoregressive model of each signal's residuals (order by AIC). Naive standard errors
  (white residuals) understate the error by 10 to 45 % on the tests' logs.

Parameters are fitted as logarithms. The finite-difference Jacobian's columns (one
evaluation each) are shared by this process and a helper process per further core, each
with the experiment prepared once: the same numbers as one process makes, sooner.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_toeplitz
from scipy.optimize import least_squares
from scipy.signal import lfilter

import cosim
from cosim.errors import UserError
from cosim.observers import Progress
from fmus import robot

from ..parallel import cores, helper_pool
from .arx import fit_percent

#: The physical parameters of the model, by the component that holds them.
COMPONENT = {"J_B": "body", "J_W": "body", "k_B": "body", "k_W": "body", "l_1": "body", "m_B": "body",
             "m_W": "body", "k_e": "motor", "k_t": "motor", "R": "motor", "L": "motor", "c3": "motor"}
FITTED = ("J_B", "J_W", "k_B", "k_W", "l_1")  # fitted unless the caller says otherwise
VISIBLE = 1e-3  # rms change of the signals, in their spreads, from doubling a parameter: identifiable above
DISTINCT = 1e-2  # smallest singular value of the column-normalised Jacobian, relative: below, confounded
#: (measured on the hanging swing: 0.13 for the body's five; 5e-4 for l_1 with m_B, 2e-4 for k_t with R)
STEP = 1e-3  # the finite differences' step in log(parameter), times max(1, |log(parameter)|)
#: s, the longest communication step of the co-simulation (the data's period divided): the
#: motor's current settles within L/R (about 1 ms), and the body feels the torque once a step,
#: so Richardson's correction holds once the step is near L/R (at 10 ms the remaining error is
#: 4 % of the lean rate at a voltage step, at 2.5 ms 0.8 %)
MAX_STEP = 0.0025
CONFIDENCE = 1.96  # half-width of the 95 % intervals, in standard errors
MAX_AR_ORDER = 20  # of the residuals' noise model
XTOL, FTOL = 1e-5, 1e-6  # least_squares' tolerances: far below the estimates' errors
FIRST_XTOL = 1e-2  # the first fit's (it only finds the weights of the second)


def defaults() -> dict:
    """Our model's values of :data:`COMPONENT` (fmus.robot, read at call time)."""
    return {name: float(robot.BODY[name] if component == "body" else robot.MOTOR[name])
            for name, component in COMPONENT.items()}


@dataclass
class GreyBox:
    values: dict  # every parameter of COMPONENT: fitted or given
    standard_errors: dict  # of the fitted ones, from the whitened covariance
    intervals: dict  # 95 % intervals of the fitted ones
    naive_errors: dict  # what white residuals would claim, for comparison
    fixed: list  # the parameters asked for that the data cannot see, kept at their given value
    gyro: dict  # the nuisance parameters: 'offset' (counts) and 'load' (counts per A)
    rms_residuals: dict  # 'rate' (rad/s) and 'angle' (rad)
    evaluations: int
    measured: dict  # 'rate' (rad/s) and 'angle' (rad) from the sensors
    fitted: dict  # the same from the co-simulation at the estimate


class Experiment:
    """One recording and the co-simulation that reproduces it for given parameters (the
    system prepared once; :meth:`close` or ``with`` releases it). ``gyro``: the sensor's
    (offset in counts, load in counts per A) if known, else fitted at each evaluation.
    ``moments``: for a log whose rows are not the moments of their samples (a HIL log), when
    each row's voltage was applied and its gyro and tacho read ('voltage', 'rate', 'angle'),
    s on the clock the robot rests from at 0; else every sample at its row's time, from the first."""

    def __init__(self, time, voltage, gyro_counts, tacho, *, phi0=math.pi, ground_contact=False, gyro=None,
                 n_motors=robot.WHEEL_MOTORS, sensitivity=robot.GYRO["sensitivity"],
                 counts_per_revolution=robot.ENCODER_COUNTS, moments=None):
        self.recipe = ((time, voltage, gyro_counts, tacho),  # what a helper process makes it again from
                       {"phi0": phi0, "ground_contact": ground_contact, "gyro": gyro, "n_motors": n_motors,
                        "sensitivity": sensitivity, "counts_per_revolution": counts_per_revolution,
                        "moments": moments})
        self.time = np.asarray(time, float) - float(time[0])
        self.moments = {name: np.asarray(moments[name], float) if moments else self.time
                        for name in ("voltage", "rate", "angle")}
        self.counts, self.sensitivity = np.asarray(gyro_counts, float), sensitivity
        self.gyro, self.n_motors = gyro, n_motors
        tacho = np.asarray(tacho, float)
        self.angle = (tacho - tacho[0]) * 2 * math.pi / counts_per_revolution
        period = float(np.mean(np.diff(self.time)))
        step = period / math.ceil(period / MAX_STEP - 1e-9)
        stop = math.ceil(max(times[-1] for times in self.moments.values()) / step - 1e-6) * step
        scenario = {
            "name": "greybox",
            "components": {  # the motor first: Gauss-Seidel hands the body the torque at the step's end
                "motor": {"fmu": "DCMotor", "parameters": {"n_motors": int(n_motors), "torque_law": "dc_inductance"}},
                "body": {"fmu": "ReactionWheelBody", "parameters": {"ground_contact": bool(ground_contact)},
                         "start": {"phi_B": float(phi0), "tau_ext": 0.0, "v": 0.0, "alpha": 0.0, "alpha_dot": 0.0}}},
            "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega"],
            "inputs": {"motor.U": {"signal": "table", "times": self.moments["voltage"].tolist(),
                                   "values": np.asarray(voltage, float).tolist(), "interpolation": "previous"}},
            "algorithm": "gauss-seidel",
            "record": {"variables": ["body.omega_B", "body.phi_rel", "motor.i", "body.on_ground"]}}
        self.steps = (step, step / 2)
        self.models = [cosim.prepare({**scenario, "experiment": {"stop": stop, "step": h}}) for h in self.steps]
        rate = self.measured_rate(self.gyro or (float(np.mean(self.counts)), 0.0), np.zeros_like(self.time))
        self.spread = (np.std(rate) or 1.0, np.std(self.angle) or 1.0)  # the signals' scales

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        for model in self.models:
            model.close()

    def simulate(self, values: dict) -> dict:
        """The co-simulated robot at the data's times: 'rate' (rad/s), 'angle' (rad, the wheel
        to the body from the start) and 'load' (A, the motors' summed |current|),
        Richardson-extrapolated over the communication step."""
        settings = {(COMPONENT[k], k): float(v) for k, v in values.items()}
        coarse, fine = (model.run(set_values=settings, progress=False).data for model in self.models)
        signals = {}
        for name, column, moments in (("rate", "body.omega_B", self.moments["rate"]),
                                      ("angle", "body.phi_rel", self.moments["angle"]),
                                      ("current", "motor.i", self.moments["rate"])):  # the gyro feels the current
            low, high = (np.interp(moments, data["time"], data[column]) for data in (coarse, fine))
            smooth = np.interp(moments, coarse["time"], coarse["body.on_ground"]) == \
                np.interp(moments, fine["time"], fine["body.on_ground"])  # across the ground contact, an event: the fine run
            signals[name] = np.where(smooth, 2 * high - low, high)
        signals["angle"] = signals["angle"] - signals["angle"][0]
        signals["load"] = self.n_motors * np.abs(signals.pop("current"))
        return signals

    def measured_rate(self, gyro, load) -> np.ndarray:
        """The gyro's counts as a lean rate, for the sensor's (offset, load coefficient)."""
        return (self.counts - gyro[0] - gyro[1] * load) / self.sensitivity

    def compare(self, values: dict):
        """(model signals, the gyro's (offset, load), the angle's constant, residuals: the
        rate's (rad/s), then the angle's (rad)) at ``values``, the nuisance parameters solved
        by least squares."""
        model = self.simulate(values)
        if self.gyro is None:
            regressors = np.column_stack([np.ones_like(self.time), model["load"]])
            gyro = tuple(np.linalg.lstsq(regressors, self.counts - self.sensitivity * model["rate"], rcond=None)[0])
        else:
            gyro = self.gyro
        shift = float(np.mean(self.angle - model["angle"]))  # where within a count the tacho started
        residuals = np.concatenate([model["rate"] - self.measured_rate(gyro, model["load"]),
                                    model["angle"] + shift - self.angle])
        return model, gyro, shift, residuals

    def fit_percent(self, values: dict) -> dict:
        """MATLAB-style fit of the model to the rate and the angle, percent."""
        model, gyro, shift, _ = self.compare(values)
        return {"rate": fit_percent(self.measured_rate(gyro, model["load"]), model["rate"]),
                "angle": fit_percent(self.angle, model["angle"] + shift)}


def fit(experiment: Experiment, start: dict, free=FITTED, helpers: int | None = None) -> GreyBox:
    """Fit the parameters ``free`` from ``start`` (a value for every parameter of
    :data:`COMPONENT`; those not free are given). ``helpers``: helper processes for the
    Jacobian's columns (default: one per further core)."""
    free = list(free)
    if len(experiment.time) < 50:
        raise UserError(f"{len(experiment.time)} samples are too few for a grey-box fit of {len(free)} parameters")
    helpers = min(cores() - 1, len(free) - 1) if helpers is None else helpers
    given = {k: v for k, v in start.items() if k not in free}
    samples = len(experiment.time)
    with _Residuals(experiment, free, given, helpers, np.repeat(experiment.spread, samples)) as model:
        origin = np.log([start[name] for name in free])
        jacobian = model.jacobian(origin, range(len(free)))
        sensitivity = np.linalg.norm(jacobian, axis=0) * math.log(2) / math.sqrt(jacobian.shape[0])
        seen = [i for i in range(len(free)) if sensitivity[i] >= VISIBLE]
        if not seen:
            raise UserError("the recording does not show any of the parameters: record a swing with the motor "
                            "driven (a PRBS voltage, as identification_hanging does)")
        _refuse_confounded([free[i] for i in seen], jacobian[:, seen])

        def full(values):
            point = origin.copy()
            point[seen] = values
            return point
        point = origin[seen]
        for tolerance in (FIRST_XTOL, XTOL):  # in the signals' spreads, then each signal in its residual's rms
            solution = least_squares(lambda values: model.residuals(full(values)), point,
                                     jac=lambda values: model.jacobian(full(values), seen), xtol=tolerance, ftol=FTOL)
            point = solution.x
            model.scale = model.scale * np.repeat(list(_rms_by_signal(solution.fun).values()), samples)
        evaluations = model.evaluations
    estimates = dict(zip(free, np.exp(full(solution.x))))
    values = {**start, **{name: float(estimates[name]) for name in free}}
    names = [free[i] for i in seen]
    covariance = _whitened_covariance(solution.jac, solution.fun, samples)
    naive = float(solution.fun @ solution.fun) / max(1, solution.fun.size - len(seen)) \
        * np.linalg.pinv(solution.jac.T @ solution.jac)
    errors, intervals, naive_errors = {}, {}, {}
    for row, name in enumerate(names):
        log_error = math.sqrt(max(covariance[row, row], 0.0))
        errors[name] = values[name] * log_error
        intervals[name] = (values[name] * math.exp(-CONFIDENCE * log_error),
                           values[name] * math.exp(CONFIDENCE * log_error))
        naive_errors[name] = values[name] * math.sqrt(max(naive[row, row], 0.0))
    signals, gyro, shift, residuals = experiment.compare(values)
    return GreyBox(values, errors, intervals, naive_errors, [name for name in free if name not in names],
                   {"offset": float(gyro[0]), "load": float(gyro[1])},
                   _rms_by_signal(residuals),
                   evaluations,
                   {"rate": experiment.measured_rate(gyro, signals["load"]), "angle": experiment.angle},
                   {"rate": signals["rate"], "angle": signals["angle"] + shift})


def _rms_by_signal(residuals) -> dict:
    """The rms of the rate's residuals (the first half) and of the angle's."""
    return dict(zip(("rate", "angle"), (float(np.sqrt(np.mean(half ** 2))) for half in np.split(residuals, 2))))


def _refuse_confounded(names, jacobian):
    """Refuse parameters whose effects on the signals the data cannot tell apart."""
    scaled = jacobian / np.linalg.norm(jacobian, axis=0)
    _, singular, right = np.linalg.svd(scaled, full_matrices=False)
    if singular[-1] < DISTINCT * singular[0]:
        involved = [name for name, weight in zip(names, right[-1]) if abs(weight) > 0.2]
        raise UserError(f"{' and '.join(involved)} cannot be told apart by this recording (only a combination of "
                        f"them moves the signals): give all but one of them (--set NAME=VALUE or --parameters FILE)")


def _whitened_covariance(jacobian, residuals, samples) -> np.ndarray:
    """The sandwich covariance of the log-parameters: each signal's residuals (``samples``
    each, one after the other) modelled as an autoregressive process."""
    bread = np.linalg.pinv(jacobian.T @ jacobian)
    meat = np.zeros_like(bread)
    for signal in range(residuals.size // samples):
        rows = slice(signal * samples, (signal + 1) * samples)
        a, innovation = _autoregression(residuals[rows])
        # S = innovation W^-1 W^-T with W the whitening filter a: J' S J = innovation |W^-T J|^2
        coloured = lfilter([1.0], a, jacobian[rows][::-1], axis=0)[::-1]
        meat += innovation * coloured.T @ coloured
    return bread @ meat @ bread


def _autoregression(series):
    """The AR model of ``series`` with the smallest AIC (Yule-Walker): (filter [1, a_1, ...],
    innovation variance)."""
    series = series - np.mean(series)
    n = series.size
    correlation = np.correlate(series, series, "full")[n - 1:n + MAX_AR_ORDER] / n
    best = (np.array([1.0]), correlation[0], math.log(correlation[0]))
    for order in range(1, MAX_AR_ORDER + 1):
        coefficients = solve_toeplitz(correlation[:order], correlation[1:order + 1])
        innovation = correlation[0] - coefficients @ correlation[1:order + 1]
        if innovation <= 0:
            break
        aic = math.log(innovation) + 2 * order / n
        if aic < best[2]:
            best = (np.concatenate([[1.0], -coefficients]), innovation, aic)
    return best[0], best[1]


class _Residuals:
    """The residuals of the free log-parameters, the last one remembered (least_squares asks
    for the residuals and then the Jacobian at the same point), and their forward-difference
    Jacobian: the last columns from the helper processes (started at once, so that they
    prepare while the first residuals run here), the first ones here meanwhile."""

    def __init__(self, experiment: Experiment, free: list, given: dict, helpers: int, scale: np.ndarray):
        self.experiment, self.free, self.given, self.helpers, self.evaluations = experiment, free, given, helpers, 0
        self.scale = scale  # of each residual: what it is measured in
        self.progress = Progress(None, unit="runs")
        self._last = (None, None)  # (log-parameters, residuals)
        self._columns = (None, {})  # (log-parameters, {index: Jacobian column})
        self.pool = helper_pool(helpers, _prepare_helper, *experiment.recipe) if helpers else None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.progress.close()
        if self.pool is not None:
            self.pool.shutdown(wait=False, cancel_futures=True)

    def values(self, log_values) -> dict:
        return {**self.given, **dict(zip(self.free, np.exp(log_values)))}

    def residuals(self, log_values) -> np.ndarray:
        log_values = np.asarray(log_values, float)
        if self._last[0] is None or not np.array_equal(self._last[0], log_values):
            self.evaluations += 1
            self._last = (log_values.copy(), _residuals(self.experiment, self.values(log_values)))
            self.progress.update(self.evaluations)
        return self._last[1] / self.scale

    def jacobian(self, log_values, columns) -> np.ndarray:
        """The Jacobian's ``columns`` (indices of the free parameters) at ``log_values``; those
        already made at this point are not made again."""
        log_values = np.asarray(log_values, float)
        self.residuals(log_values)
        centre = self._last[1]
        if not np.array_equal(self._columns[0], log_values):
            self._columns = (log_values.copy(), {})
        made = self._columns[1]
        wanted = [i for i in columns if i not in made]
        points = []
        for i in wanted:
            point = log_values.copy()
            point[i] += STEP * max(1.0, abs(log_values[i]))
            points.append(point)
        here = len(points) - len(points) * self.helpers // (self.helpers + 1)
        elsewhere = [self.pool.submit(_helper_residuals, self.values(point)) for point in points[here:]]
        results = [_residuals(self.experiment, self.values(point)) for point in points[:here]] \
            + [f.result() for f in elsewhere]
        self.evaluations += len(points)
        self.progress.update(self.evaluations)
        for i, point, result in zip(wanted, points, results):
            made[i] = (result - centre) / (point[i] - log_values[i])  # the step as the floating-point numbers took it
        return np.column_stack([made[i] for i in columns]) / self.scale[:, None]


def _residuals(experiment: Experiment, values: dict) -> np.ndarray:
    """The output errors of the co-simulation at ``values``."""
    try:
        return experiment.compare(values)[3]
    except cosim.RunError:  # parameters where the coupled model blows up: far from the data
        return np.full(2 * len(experiment.time), 1e3)


_HELPER_EXPERIMENT = None  # in a helper process: the experiment, prepared once


def _prepare_helper(arguments, options):
    global _HELPER_EXPERIMENT
    _HELPER_EXPERIMENT = Experiment(*arguments, **options)
    return _HELPER_EXPERIMENT


def _helper_residuals(values):
    return _residuals(_HELPER_EXPERIMENT, values)
