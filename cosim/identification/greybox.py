"""Grey-box estimation: the physical parameters J_B, J_W, k_B, k_W and l by output-error
fitting of the co-simulated robot (body and motor FMUs) to recorded sensor data, with
scipy's least_squares; standard errors from the Jacobian at the optimum.

The data are the hanging experiment's: the motor voltage, the gyro counts and the tacho
count. The gyro is compared as a rate (counts minus their mean, divided by the
sensitivity), the tacho as the wheel's angle relative to the body.
"""

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from ..execution import RunError, run
from ..errors import UserError

NAMES = ("J_B", "J_W", "k_B", "k_W", "l")
SCENARIO = """
components:
  body:
    fmu: ReactionWheelBody
    parameters: {{J_B: {J_B}, J_W: {J_W}, k_B: {k_B}, k_W: {k_W}, l_1: {l}, ground_contact: false}}
    start: {{phi_B: {phi0}, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}}
  motor:
    fmu: DCMotor
    parameters: {{n_motors: 2}}
connections:
  - motor.tau -> body.tau
  - body.omega_rel -> motor.omega
inputs:
  motor.U: {{signal: table, file: voltage.csv, interpolation: previous}}
experiment: {{stop: {stop}, step: {step}}}
algorithm: gauss-seidel
record: {{variables: [body.omega_B, body.phi_rel]}}
"""


@dataclass
class GreyBox:
    values: dict
    standard_errors: dict
    rms_residual: float
    evaluations: int
    measured: dict  # 'rate' (rad/s) and 'angle' (rad) from the sensors
    fitted: dict  # the same from the co-simulation at the estimate


def fit(time, voltage, gyro_counts, tacho, initial: dict, phi0=math.pi, sensitivity=180 / math.pi,
        counts_per_revolution=360, step=None) -> GreyBox:
    """Fit the five parameters from ``initial`` (a dict of NAMES); returns values and errors."""
    time = np.asarray(time, float)
    if len(time) < 50:
        raise UserError(f"{len(time)} samples are too few for a grey-box fit of {len(NAMES)} parameters")
    rate = (np.asarray(gyro_counts, float) - np.mean(gyro_counts)) / sensitivity
    angle = np.asarray(tacho, float) * 2 * math.pi / counts_per_revolution
    scale = np.array([np.std(rate) or 1.0, np.std(angle) or 1.0])
    period = float(np.mean(np.diff(time)))
    step = step or period
    with tempfile.TemporaryDirectory(prefix="singletrack_greybox_") as folder:
        folder = Path(folder)
        (folder / "voltage.csv").write_text("time,U\n" + "\n".join(f"{float(t)!r},{float(u)!r}" for t, u in zip(time - time[0], voltage)))
        evaluations = 0

        def simulate(values):
            (folder / "model.yaml").write_text(SCENARIO.format(phi0=phi0, stop=time[-1] - time[0], step=step, **values))
            data = run(folder / "model.yaml", folder / "out", progress=False, plots=False).data
            return (np.interp(time - time[0], data["time"], data["body.omega_B"]),
                    np.interp(time - time[0], data["time"], data["body.phi_rel"]))

        def residuals(log_values):
            nonlocal evaluations
            evaluations += 1
            values = dict(zip(NAMES, np.exp(log_values)))
            try:
                simulated_rate, simulated_angle = simulate(values)
            except RunError:  # parameters where the coupled model blows up: far from the data
                return np.full(2 * len(time), 1e3)
            return np.concatenate([(simulated_rate - rate) / scale[0], (simulated_angle - angle) / scale[1]])

        start = np.log([initial[name] for name in NAMES])
        solution = least_squares(residuals, start, x_scale=1.0, diff_step=1e-3, xtol=1e-8, ftol=1e-10)
        fitted_rate, fitted_angle = simulate(dict(zip(NAMES, np.exp(solution.x))))
    jacobian = solution.jac
    dof = max(1, solution.fun.size - len(NAMES))
    variance = float(solution.fun @ solution.fun) / dof
    covariance = variance * np.linalg.pinv(jacobian.T @ jacobian)
    values = dict(zip(NAMES, np.exp(solution.x)))
    errors = {name: values[name] * math.sqrt(max(covariance[i, i], 0.0)) for i, name in enumerate(NAMES)}
    return GreyBox(values, errors, float(np.sqrt(np.mean(solution.fun ** 2))), evaluations,
                   {"rate": rate, "angle": angle}, {"rate": fitted_rate, "angle": fitted_angle})
