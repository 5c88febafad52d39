"""From an identified ARX model of the hanging robot to its physical parameters.

The robot hanging at phi_B = pi, linearised (sin(pi + d) = -d), driven through the two
motors' DC model, U -> tau = n k_t (U - k_e (omega_W - omega_B)) / R, is a third-order
system whose response depends on J_B, J_W, k_B and l (k_W is too small to matter). Its
zero-order-hold discretisation is fitted to the ARX model's frequency response, from a
decade below the swing to half the Nyquist frequency, by scipy's least_squares.
"""

import math

import control
import numpy as np
from scipy.optimize import least_squares

from cosim.errors import UserError
from fmus import robot

from .arx import Arx

FITTED = ("J_B", "J_W", "k_B", "l")
KNOWN = {"m_B": robot.BODY["m_B"], "m_W": robot.BODY["m_W"], "k_W": robot.BODY["k_W"], "g": robot.G,
         "n_motors": robot.WHEEL_MOTORS, **{k: robot.MOTOR[k] for k in ("k_t", "k_e", "R")}}
#: What the ARX output measures: (row of the output matrix over [omega_B, delta, omega_W], scale).
MEASUREMENTS = {"wheel-speed": ([0.0, 0.0, 1.0], 1.0),
                "gyro-counts": ([1.0, 0.0, 0.0], robot.GYRO["sensitivity"])}


def hanging_model(values: dict, known: dict = KNOWN) -> control.StateSpace:
    """States [omega_B, delta = phi_B - pi, omega_W], input U (V)."""
    J_B, J_W, k_B, l = (values[name] for name in FITTED)
    gain = known["n_motors"] * known["k_t"] / known["R"]
    back_emf = gain * known["k_e"]
    M, k_W = (known["m_B"] + known["m_W"]) * l, known["k_W"]
    A = [[(-(k_W + k_B) - back_emf) / J_B, -M * known["g"] / J_B, (k_W + back_emf) / J_B],
         [1.0, 0.0, 0.0],
         [(k_W + back_emf) / J_W, 0.0, -(k_W + back_emf) / J_W]]
    B = [[-gain / J_B], [0.0], [gain / J_W]]
    return control.ss(A, B, np.eye(3), np.zeros((3, 1)))


def arx_response(model: Arx, omega):
    z = np.exp(1j * omega * model.sample_period)
    numerator = sum(b * z ** -(model.nk + k) for k, b in enumerate(model.b))
    denominator = 1 + sum(a * z ** -(k + 1) for k, a in enumerate(model.a))
    return numerator / denominator


def arx_to_physical(model: Arx, measured: str, initial: dict) -> dict:
    """The physical parameters whose discretised model matches ``model``; ``measured`` is one of
    :data:`MEASUREMENTS` (what the ARX output was)."""
    if measured not in MEASUREMENTS:
        raise UserError(f"--physical {measured}: use one of {', '.join(MEASUREMENTS)}")
    row, scale = MEASUREMENTS[measured]
    T = model.sample_period
    omega = np.logspace(np.log10(0.5), np.log10(0.5 * math.pi / T), 60)
    target = arx_response(model, omega)

    def residuals(log_values):
        system = hanging_model(dict(zip(FITTED, np.exp(log_values))))
        discrete = control.c2d(control.ss(system.A, system.B, [row], [[0.0]]), T, "zoh")
        response = scale * np.asarray(control.frequency_response(discrete, omega).complex).ravel()
        error = (response - target) / np.abs(target)
        return np.concatenate([error.real, error.imag])

    solution = least_squares(residuals, np.log([initial[name] for name in FITTED]), xtol=1e-10, ftol=1e-12)
    values = dict(zip(FITTED, np.exp(solution.x)))
    values["relative_misfit"] = float(np.sqrt(np.mean(solution.fun ** 2)))
    return values
