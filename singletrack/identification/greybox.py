"""Grey-box estimation: the physical parameters J_B, J_W, k_B, k_W and l by output-error
fitting of the co-simulated robot (body and motor FMUs) to recorded sensor data, with
scipy's least_squares; standard errors from the Jacobian at the optimum. The same
co-simulation then checks the estimate on a second recording (the 8 V step, Fig. 19).

Parameters are fitted as logarithms. One the data cannot see (doubling it moves the
fitted signals by less than :data:`VISIBLE` of their spread, at the initial values) keeps
its initial value and is reported as not identifiable: fitting it only drifts it to
wherever it soaks up model error (the wheel's friction goes to 1e-24 on the hanging
swing). The finite-difference Jacobian's columns (one co-simulation each) are shared by
this process and a helper process per further core, each with the experiment prepared
once: the same numbers as one process makes, sooner.

An experiment is the motor voltage, the gyro counts and the tacho count. The gyro is
compared as a rate (counts minus the offset, divided by the sensitivity; the offset is the
mean of the hanging swing's counts, or of the first samples at rest), the tacho as the
wheel's angle relative to the body.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

import cosim
from cosim.errors import UserError
from cosim.observers import Progress
from fmus.robot import ENCODER_COUNTS, GYRO, WHEEL_MOTORS

from ..parallel import cores, helper_pool
from .arx import fit_percent

NAMES = ("J_B", "J_W", "k_B", "k_W", "l")
VISIBLE = 1e-3  # rms change of the signals, in their spreads, from doubling a parameter: identifiable above
STEP = 1e-3  # the finite differences' step in log(parameter), times max(1, |log(parameter)|)
BODY_PARAMETER = {"J_B": "J_B", "J_W": "J_W", "k_B": "k_B", "k_W": "k_W", "l": "l_1"}


@dataclass
class GreyBox:
    values: dict
    standard_errors: dict  # 0 for the parameters kept at their initial value
    fixed: list  # the parameters the data cannot see, kept at their initial value
    rms_residual: float
    evaluations: int
    measured: dict  # 'rate' (rad/s) and 'angle' (rad) from the sensors
    fitted: dict  # the same from the co-simulation at the estimate


class Experiment:
    """One recording and the co-simulation that reproduces it for given parameters (the
    system prepared once; :meth:`close` or ``with`` releases it)."""

    def __init__(self, time, voltage, gyro_counts, tacho, *, phi0=math.pi, ground_contact=False,
                 offset=None, step=None, sensitivity=GYRO["sensitivity"], counts_per_revolution=ENCODER_COUNTS):
        self.recipe = ((time, voltage, gyro_counts, tacho),  # what a helper process makes it again from
                       {"phi0": phi0, "ground_contact": ground_contact, "offset": offset, "step": step,
                        "sensitivity": sensitivity, "counts_per_revolution": counts_per_revolution})
        self.time = np.asarray(time, float) - float(time[0])
        counts = np.asarray(gyro_counts, float)
        self.rate = (counts - (np.mean(counts) if offset is None else offset)) / sensitivity
        self.angle = np.asarray(tacho, float) * 2 * math.pi / counts_per_revolution
        self.spread = (np.std(self.rate) or 1.0, np.std(self.angle) or 1.0)  # the residuals' scales
        step = step or float(np.mean(np.diff(self.time)))
        stop = round(self.time[-1] / step) * step
        self.model = cosim.prepare({
            "name": "greybox",
            "components": {
                "body": {"fmu": "ReactionWheelBody", "parameters": {"ground_contact": bool(ground_contact)},
                         "start": {"phi_B": float(phi0), "tau_ext": 0.0, "v": 0.0, "alpha": 0.0, "alpha_dot": 0.0}},
                "motor": {"fmu": "DCMotor", "parameters": {"n_motors": WHEEL_MOTORS}}},
            "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega"],
            "inputs": {"motor.U": {"signal": "table", "times": self.time.tolist(),
                                   "values": np.asarray(voltage, float).tolist(), "interpolation": "previous"}},
            "experiment": {"stop": stop, "step": step},
            "algorithm": "gauss-seidel",
            "record": {"variables": ["body.omega_B", "body.phi_rel"]}})

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self.model.close()

    def simulate(self, values: dict):
        """(lean rate, wheel angle to body) of the co-simulated robot at the data's times."""
        data = self.model.run(set_values={("body", BODY_PARAMETER[k]): float(v) for k, v in values.items()},
                              progress=False).data
        return (np.interp(self.time, data["time"], data["body.omega_B"]),
                np.interp(self.time, data["time"], data["body.phi_rel"]))

    def fit_percent(self, values: dict) -> dict:
        """MATLAB-style fit of the model to the rate and the angle, percent."""
        rate, angle = self.simulate(values)
        return {"rate": fit_percent(self.rate, rate), "angle": fit_percent(self.angle, angle)}


def fit(experiment: Experiment, initial: dict, helpers: int | None = None) -> GreyBox:
    """Fit the five parameters from ``initial`` (a dict of NAMES); returns values and errors.
    ``helpers``: helper processes for the Jacobian's columns (default: one per further core)."""
    if len(experiment.time) < 50:
        raise UserError(f"{len(experiment.time)} samples are too few for a grey-box fit of {len(NAMES)} parameters")
    helpers = min(cores() - 1, len(NAMES) - 1) if helpers is None else helpers
    start = np.log([initial[name] for name in NAMES])
    with _Residuals(experiment, helpers) as model:
        everything = range(len(NAMES))
        sensitivity = np.linalg.norm(model.jacobian(start, everything), axis=0) * math.log(2) \
            / math.sqrt(2 * len(experiment.time))
        free = [i for i in everything if sensitivity[i] >= VISIBLE]
        if not free:
            raise UserError("the recording does not show any of the parameters: record a swing with the motor "
                            "driven (a PRBS voltage, as identification_hanging does)")

        def with_free(values):
            full = start.copy()
            full[free] = values
            return full
        solution = least_squares(lambda values: model.residuals(with_free(values)), start[free],
                                 jac=lambda values: model.jacobian(with_free(values), free), xtol=1e-8, ftol=1e-10)
        evaluations = model.evaluations
    estimates = np.exp(with_free(solution.x))
    values = {name: float(estimates[i]) if i in free else initial[name] for i, name in enumerate(NAMES)}
    dof = max(1, solution.fun.size - len(free))
    covariance = float(solution.fun @ solution.fun) / dof * np.linalg.pinv(solution.jac.T @ solution.jac)
    errors = dict.fromkeys(NAMES, 0.0)
    for row, i in enumerate(free):
        errors[NAMES[i]] = values[NAMES[i]] * math.sqrt(max(covariance[row, row], 0.0))
    rate, angle = experiment.simulate(values)
    return GreyBox(values, errors, [NAMES[i] for i in everything if i not in free],
                   float(np.sqrt(np.mean(solution.fun ** 2))), evaluations,
                   {"rate": experiment.rate, "angle": experiment.angle}, {"rate": rate, "angle": angle})


def _residuals(experiment: Experiment, log_values) -> np.ndarray:
    """The scaled output errors of the co-simulation at exp(``log_values``)."""
    scale = experiment.spread
    try:
        rate, angle = experiment.simulate(dict(zip(NAMES, np.exp(log_values))))
    except cosim.RunError:  # parameters where the coupled model blows up: far from the data
        return np.full(2 * len(experiment.time), 1e3)
    return np.concatenate([(rate - experiment.rate) / scale[0], (angle - experiment.angle) / scale[1]])


class _Residuals:
    """The residuals of the five log-parameters, the last one remembered (least_squares asks
    for the residuals and then the Jacobian at the same point), and their forward-difference
    Jacobian: the last columns from the helper processes (started at once, so that they
    prepare while the first residuals run here), the first ones here meanwhile."""

    def __init__(self, experiment: Experiment, helpers: int):
        self.experiment, self.helpers, self.evaluations = experiment, helpers, 0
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

    def residuals(self, log_values) -> np.ndarray:
        log_values = np.asarray(log_values, float)
        if self._last[0] is None or not np.array_equal(self._last[0], log_values):
            self.evaluations += 1
            self._last = (log_values.copy(), _residuals(self.experiment, log_values))
            self.progress.update(self.evaluations)
        return self._last[1]

    def jacobian(self, log_values, columns) -> np.ndarray:
        """The Jacobian's ``columns`` (indices of NAMES) at ``log_values``; those already made
        at this point are not made again."""
        centre, log_values = self.residuals(log_values), np.asarray(log_values, float)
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
        elsewhere = [self.pool.submit(_helper_residuals, point) for point in points[here:]]
        results = [_residuals(self.experiment, point) for point in points[:here]] + [f.result() for f in elsewhere]
        self.evaluations += len(points)
        self.progress.update(self.evaluations)
        for i, point, result in zip(wanted, points, results):
            made[i] = (result - centre) / (point[i] - log_values[i])  # the step as the floating-point numbers took it
        return np.column_stack([made[i] for i in columns])


_HELPER_EXPERIMENT = None  # in a helper process: the experiment, prepared once


def _prepare_helper(arguments, options):
    global _HELPER_EXPERIMENT
    _HELPER_EXPERIMENT = Experiment(*arguments, **options)
    return _HELPER_EXPERIMENT


def _helper_residuals(log_values):
    return _residuals(_HELPER_EXPERIMENT, log_values)
