"""Grey-box estimation: the physical parameters J_B, J_W, k_B, k_W and l by output-error
fitting of the co-simulated robot (body and motor FMUs) to recorded sensor data, with
scipy's least_squares; standard errors from the Jacobian at the optimum. The same
co-simulation then checks the estimate on a second recording (the 8 V step, Fig. 19).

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
from fmus.robot import ENCODER_COUNTS, GYRO, WHEEL_MOTORS

from .arx import fit_percent

NAMES = ("J_B", "J_W", "k_B", "k_W", "l")
BODY_PARAMETER = {"J_B": "J_B", "J_W": "J_W", "k_B": "k_B", "k_W": "k_W", "l": "l_1"}


@dataclass
class GreyBox:
    values: dict
    standard_errors: dict
    rms_residual: float
    evaluations: int
    measured: dict  # 'rate' (rad/s) and 'angle' (rad) from the sensors
    fitted: dict  # the same from the co-simulation at the estimate


class Experiment:
    """One recording and the co-simulation that reproduces it for given parameters (the
    system prepared once; :meth:`close` or ``with`` releases it)."""

    def __init__(self, time, voltage, gyro_counts, tacho, *, phi0=math.pi, ground_contact=False,
                 offset=None, step=None, sensitivity=GYRO["sensitivity"], counts_per_revolution=ENCODER_COUNTS):
        self.time = np.asarray(time, float) - float(time[0])
        counts = np.asarray(gyro_counts, float)
        self.rate = (counts - (np.mean(counts) if offset is None else offset)) / sensitivity
        self.angle = np.asarray(tacho, float) * 2 * math.pi / counts_per_revolution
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


def fit(experiment: Experiment, initial: dict) -> GreyBox:
    """Fit the five parameters from ``initial`` (a dict of NAMES); returns values and errors."""
    if len(experiment.time) < 50:
        raise UserError(f"{len(experiment.time)} samples are too few for a grey-box fit of {len(NAMES)} parameters")
    scale = np.array([np.std(experiment.rate) or 1.0, np.std(experiment.angle) or 1.0])
    evaluations = 0

    def residuals(log_values):
        nonlocal evaluations
        evaluations += 1
        try:
            rate, angle = experiment.simulate(dict(zip(NAMES, np.exp(log_values))))
        except cosim.RunError:  # parameters where the coupled model blows up: far from the data
            return np.full(2 * len(experiment.time), 1e3)
        return np.concatenate([(rate - experiment.rate) / scale[0], (angle - experiment.angle) / scale[1]])

    solution = least_squares(residuals, np.log([initial[name] for name in NAMES]), diff_step=1e-3,
                             xtol=1e-8, ftol=1e-10)
    values = dict(zip(NAMES, np.exp(solution.x)))
    dof = max(1, solution.fun.size - len(NAMES))
    covariance = float(solution.fun @ solution.fun) / dof * np.linalg.pinv(solution.jac.T @ solution.jac)
    errors = {name: values[name] * math.sqrt(max(covariance[i, i], 0.0)) for i, name in enumerate(NAMES)}
    rate, angle = experiment.simulate(values)
    return GreyBox(values, errors, float(np.sqrt(np.mean(solution.fun ** 2))), evaluations,
                   {"rate": experiment.rate, "angle": experiment.angle}, {"rate": rate, "angle": angle})
