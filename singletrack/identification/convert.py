"""From an identified ARX model of the hanging robot to its physical parameters.

The robot hanging at phi_B = pi, linearised (sin(pi + d) = -d), driven through its motors
with their inductance, L i' = U - k_e (omega_W - omega_B) - R i and tau = n k_t i, is a
fourth-order system whose response depends on J_B, J_W, k_B and l_1 (k_W is too small to
matter), given the masses and the motor. Its zero-order-hold discretisation is fitted to
the ARX model's frequency response, from a decade below the swing to half the Nyquist
frequency, by scipy's least_squares. The motor's electrical time constant L/R (about
1 ms) is far above that range, but it shifts the phase the fit reads l_1 from: on an
independent simulation at 10 ms, ARX(4,4,1) gives J_B, J_W, k_B, l_1 within 1 % with it and
J_B +100 %, l_1 +115 % without; ARX(3,3,1), one order short, l_1 -64 %. Lower orders are refused.
"""

import math

import control
import numpy as np
from scipy.optimize import least_squares

from cosim.errors import UserError
from fmus import robot

from .arx import Arx

FITTED = ("J_B", "J_W", "k_B", "l_1")
ORDER = 4  # of the hanging robot with its motors' inductance
#: What the ARX output measures: (row of the output matrix over [omega_B, delta, omega_W, i], scale).
MEASUREMENTS = {"wheel-speed": ([0.0, 0.0, 1.0, 0.0], 1.0),
                "gyro-counts": ([1.0, 0.0, 0.0, 0.0], robot.GYRO["sensitivity"])}


def hanging_model(values: dict, n_motors: int = robot.WHEEL_MOTORS) -> control.StateSpace:
    """States [omega_B, delta = phi_B - pi, omega_W, i], input U (V); ``values`` holds
    the body's and one motor's parameters (greybox.COMPONENT)."""
    J_B, J_W, k_B, k_W = (values[name] for name in ("J_B", "J_W", "k_B", "k_W"))
    k_e, k_t, R, L = (values[name] for name in ("k_e", "k_t", "R", "L"))
    M, torque = (values["m_B"] + values["m_W"]) * values["l_1"], n_motors * k_t
    A = [[-(k_W + k_B) / J_B, -M * robot.G / J_B, k_W / J_B, -torque / J_B],
         [1.0, 0.0, 0.0, 0.0],
         [k_W / J_W, 0.0, -k_W / J_W, torque / J_W],
         [k_e / L, 0.0, -k_e / L, -R / L]]
    B = [[0.0], [0.0], [0.0], [1.0 / L]]
    return control.ss(A, B, np.eye(4), np.zeros((4, 1)))


def physical_response(values: dict, measured: str, sample_period: float, omega, n_motors: int = robot.WHEEL_MOTORS):
    """The frequency response of the discretised hanging robot at ``omega`` (rad/s), in the
    units of the ARX output ``measured``."""
    row, scale = MEASUREMENTS[measured]
    system = hanging_model(values, n_motors)
    discrete = control.c2d(control.ss(system.A, system.B, [row], [[0.0]]), sample_period, "zoh")
    return scale * np.asarray(control.frequency_response(discrete, omega).complex).ravel()


def arx_response(model: Arx, omega):
    z = np.exp(1j * omega * model.sample_period)
    numerator = sum(b * z ** -(model.nk + k) for k, b in enumerate(model.b))
    denominator = 1 + sum(a * z ** -(k + 1) for k, a in enumerate(model.a))
    return numerator / denominator


def frequencies(model: Arx):
    """From a decade below the swing to half the Nyquist frequency, rad/s."""
    return np.logspace(np.log10(0.5), np.log10(0.5 * math.pi / model.sample_period), 60)


def arx_to_physical(model: Arx, measured: str, start: dict, n_motors: int = robot.WHEEL_MOTORS) -> dict:
    """The values of :data:`FITTED` whose discretised model matches ``model``, from ``start``
    (every parameter; those not fitted are given); ``measured`` is one of
    :data:`MEASUREMENTS` (what the ARX output was)."""
    if measured not in MEASUREMENTS:
        raise UserError(f"--physical {measured}: use one of {', '.join(MEASUREMENTS)}")
    if model.na < ORDER or model.nb < ORDER:
        raise UserError(f"--physical: ARX({model.na},{model.nb},{model.nk}) cannot hold the hanging robot, which "
                        f"the motors' inductance makes order {ORDER} (a lower order moves l_1 by tens of percent): "
                        f"give --orders {ORDER},{ORDER},1")
    omega = frequencies(model)
    target = arx_response(model, omega)

    def residuals(log_values):
        values = {**start, **dict(zip(FITTED, np.exp(log_values)))}
        error = (physical_response(values, measured, model.sample_period, omega, n_motors) - target) / np.abs(target)
        return np.concatenate([error.real, error.imag])

    solution = least_squares(residuals, np.log([start[name] for name in FITTED]), xtol=1e-10, ftol=1e-12)
    values = dict(zip(FITTED, np.exp(solution.x)))
    values["relative_misfit"] = float(np.sqrt(np.mean(solution.fun ** 2)))
    return values
