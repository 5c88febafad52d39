"""Physical parameters from simple experiments (thesis 3.1.1.1 and 3.2).

- The hanging swing: a damped oscillation fitted to it gives the undamped period, then l.
  Eq. 37 (l = T^2 g / 4 pi^2) treats the robot as a point mass. For the real, physical
  pendulum T = 2 pi sqrt(J_B / (m g l)), so with the inertia about the pivot known
  l = 4 pi^2 J_B / (m g T^2); both are reported.
- The motor's stall curve U = c3 tau^3 + c1 tau (eq. 43) and its no-load speed
  omega = s1 U - s0 (eq. 42), by linear least squares with standard errors; from them the
  DC motor's constants (:func:`motor_from_curves`).
"""

import math
from dataclasses import dataclass

import numpy as np

from fmus import robot

from cosim.errors import UserError


@dataclass
class Estimate:
    value: float
    standard_error: float


def swing(time, angle) -> dict:
    """A free, damped swing fitted by angle = c + A exp(-sigma t) cos(omega_d t + p).

    Returns the damped and undamped periods (s), the undamped one's standard error and the
    decay rate (1/s): the undamped ``period`` = 2 pi / sqrt(omega_d^2 + sigma^2) is what eq. 37
    needs; with the robot's k_B of Table 4 the swing is damped too strongly (zeta near 0.7) to
    read it off crossings.
    """
    from scipy.optimize import curve_fit

    time, angle = np.asarray(time, float), np.asarray(angle, float)
    if np.ptp(angle) == 0:
        raise UserError("the swing signal is constant: no period to measure")
    time = time - time[0]
    centred = angle - angle[-len(angle) // 4:].mean()
    spectrum = np.abs(np.fft.rfft(centred * np.hanning(len(centred))))
    frequencies = np.fft.rfftfreq(len(centred), d=float(np.mean(np.diff(time))))
    omega_guess = 2 * math.pi * frequencies[1 + int(np.argmax(spectrum[1:]))]

    def model(t, c, amplitude, sigma, omega, phase):
        return c + amplitude * np.exp(-sigma * t) * np.cos(omega * t + phase)

    start = [angle[-len(angle) // 4:].mean(), centred[0], 1.0, omega_guess, 0.0]
    try:
        with np.errstate(over="ignore", invalid="ignore"):  # trial steps of the fit may overflow
            (c, amplitude, sigma, omega, phase), covariance = curve_fit(model, time, angle, p0=start, maxfev=20000)
    except RuntimeError:
        raise UserError("the swing does not look like a damped oscillation; record a free swing") from None
    natural = math.sqrt(omega ** 2 + sigma ** 2)
    gradient = -2 * math.pi / natural ** 3 * np.array([sigma, abs(omega)])  # of the period in (sigma, |omega|)
    spread = covariance[2:4, 2:4] if np.all(np.isfinite(covariance)) else np.full((2, 2), np.inf)
    return {"period": 2 * math.pi / natural, "period_error": float(math.sqrt(gradient @ spread @ gradient)),
            "damped_period": 2 * math.pi / abs(omega), "decay": sigma,
            "rms_residual": float(np.sqrt(np.mean((angle - model(time, c, amplitude, sigma, omega, phase)) ** 2)))}


def free_part(time, signal) -> tuple:
    """(time, signal) from the swing's largest excursion on: before it a hand may hold or push
    the robot, after it the swing is free."""
    time, signal = np.asarray(time, float), np.asarray(signal, float)
    excursion = np.abs(signal - np.median(signal[-len(signal) // 4:]))
    start = int(np.argmax(excursion))
    if len(signal) - start < 10:
        raise UserError("the swing's largest excursion comes at its end: record the free swing after the push")
    return time[start:], signal[start:]


def centre_of_gravity(period: float, g: float, inertia: float | None = None, mass: float | None = None):
    """(l by eq. 37, l of the physical pendulum or None)."""
    point_mass = period ** 2 * g / (4 * math.pi ** 2)
    physical = None if inertia is None or mass is None else 4 * math.pi ** 2 * inertia / (mass * g * period ** 2)
    return point_mass, physical


def _least_squares(X, y):
    if len(y) <= X.shape[1]:
        raise UserError(f"{len(y)} points are too few to fit {X.shape[1]} coefficients")
    theta, *_ = np.linalg.lstsq(X, y, rcond=None)
    residual = y - X @ theta
    variance = float(residual @ residual) / (len(y) - X.shape[1])
    covariance = variance * np.linalg.inv(X.T @ X)
    return [Estimate(float(t), float(math.sqrt(max(c, 0.0)))) for t, c in zip(theta, np.diag(covariance))]


def stall_curve(torque, voltage) -> dict:
    """Eq. 43: U = c3 tau^3 + c1 tau."""
    torque, voltage = np.asarray(torque, float), np.asarray(voltage, float)
    c3, c1 = _least_squares(np.column_stack([torque ** 3, torque]), voltage)
    return {"c3": c3, "c1": c1}


def no_load_speed(voltage, speed) -> dict:
    """Eq. 42: omega = s1 U - s0."""
    voltage, speed = np.asarray(voltage, float), np.asarray(speed, float)
    s1, minus_s0 = _least_squares(np.column_stack([voltage, np.ones_like(voltage)]), speed)
    return {"s1": s1, "s0": Estimate(-minus_s0.value, minus_s0.standard_error)}


def motor_from_curves(curves: dict, given: dict) -> dict:
    """The motor's k_e, k_t, R from the curves' coefficients in ``curves`` (s1 with s0, and/or
    c1), the rest from ``given``, as ``fmus/robot.py`` calibrates its motor: k_e = k_t puts the
    no-load speed U / k_e on the measured one at U_max, and R = c1 k_t is the stall curve's
    slope at zero torque and c3 its cubic, the driver's drop (eq. 43)."""
    motor = {name: given[name] for name in ("k_e", "k_t", "R", "c3")}
    if "s1" in curves:
        s0 = curves.get("s0", robot.MEASURED_MOTOR["s0"])
        motor["k_e"] = motor["k_t"] = robot.back_emf_constant(curves["s1"], s0, robot.MOTOR["U_max"])
    if "c1" in curves:
        motor["R"] = curves["c1"] * motor["k_t"]
    if "c3" in curves:
        motor["c3"] = curves["c3"]
    return motor
