"""The numbers of a design report, with python-control: poles with their damping and natural
frequency (``control.damp``), the margins of the loop broken at the plant input
(``control.stability_margins``) with the delay margin, and the BalanceController's Kalman
filter (the FMU's own computation) with its estimator poles.

:func:`analyse` gathers them into one JSON-ready document; :mod:`.report` writes it as text
and a pole-zero map.
"""

import math
import warnings

import control
import numpy as np
import scipy.linalg

from fmus.balance_controller import BalanceController, kalman_model
from fmus.nxt_motor import BACK_EMF, MOTOR_IN_DESIGN
from . import models
from .lqr import Design

#: What the BalanceController's Kalman filter estimates and measures (fmus/balance_controller.py).
FILTER_STATES = ["omega_B", "phi_B", "omega_W", "phi_rel", "bias", "disturbance"]
FILTER_MEASUREMENTS = ["gyro rate", "encoder angle"]
#: The filter's noise parameters, as the report lists them.
NOISE_PARAMETERS = ("gyro_noise", "bias_random_walk", "torque_noise", "disturbance_torque", "disturbance_time")
#: The models the BalanceController balances (eq. 19: its filter's model).
BALANCED = ("reaction-wheel", "reaction-wheel-motor")


def damping(system: control.StateSpace) -> list[dict]:
    """Each pole of ``system`` with its natural frequency (rad/s) and damping ratio, as
    ``control.damp`` gives them (a discrete pole through s = ln(z) / T)."""
    with warnings.catch_warnings(), np.errstate(divide="ignore", invalid="ignore"):
        warnings.simplefilter("ignore")  # a discrete pole at z = 0 has no finite s
        wn, zeta, poles = control.damp(system, doprint=False)
    return [{"pole": [float(p.real), float(p.imag)], "wn": float(w), "zeta": float(z) if np.isfinite(z) else None}
            for w, z, p in sorted(zip(wn, zeta, poles), key=lambda row: row[0])]  # no damping at s = 0


def closed_loop(plant: control.StateSpace, K: np.ndarray) -> control.StateSpace:
    """x' = (A - B K) x (or x+), its states observed: what ``damping`` takes."""
    n = plant.nstates
    return control.ss(plant.A - plant.B @ K, plant.B, np.eye(n), np.zeros((n, 1)), plant.dt)


def loop_at_plant_input(plant: control.StateSpace, K: np.ndarray) -> control.StateSpace:
    """L = K (sI - A)^-1 B (or z): the loop u = -L u broken at the plant's input, on the
    plant's controllable part (a mode the input cannot move, the planar model's steering
    angle, does not enter L; stability_margins would meet its pole on the axis)."""
    A, B = np.asarray(plant.A), np.asarray(plant.B)
    reachable = control.ctrb(A, B)
    if np.linalg.matrix_rank(reachable) == plant.nstates:
        return control.ss(A, B, K, np.zeros((1, 1)), plant.dt)
    basis = scipy.linalg.orth(reachable)  # orthonormal, A-invariant
    return control.ss(basis.T @ A @ basis, basis.T @ B, K @ basis, np.zeros((1, 1)), plant.dt)


def margins(loop: control.StateSpace) -> dict:
    """Gain, phase and delay margins of ``loop`` (negative feedback), by
    ``control.stability_margins``, as MATLAB's ``allmargin`` lists them.

    Gain margins are factors with their phase-crossover frequency: ``gain`` every crossing,
    ``gain_lower`` and ``gain_upper`` the nearest below and above 1, between which the loop is
    stable (its stability can change only there). At the ends of the frequency range, 0 and a
    discrete loop's pi/T, L is real and a crossing is L < 0: these two are evaluated here,
    as stability_margins misses the one at pi/T and is inexact at 0 for a discrete loop with
    a pole near z = 1. The delay margin is the smallest phase margin over its crossover
    frequency, in s (a discrete loop's also in sample periods)."""
    gm, pm, _, wpc, wgc, _ = control.stability_margins(loop, returnall=True)
    discrete = loop.isdtime(strict=True)
    nyquist = math.pi / loop.dt if discrete else math.inf
    crossings = [(float(g), float(w)) for g, w in zip(gm, wpc) if np.isfinite(g) and 0 < w < nyquist * (1 - 1e-9)]
    for frequency, point in [(0.0, 1.0 if discrete else 0.0)] + ([(nyquist, -1.0)] if discrete else []):
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # L at a pole of the loop: no crossing there
            value = complex(np.squeeze(loop(point)))
        if np.isfinite(value) and value.real < 0:
            crossings.append((-1.0 / value.real, frequency))
    gains = [{"factor": g, "frequency": w} for g, w in sorted(crossings)]
    result = {"gain": gains, "gain_lower": max((g for g in gains if g["factor"] < 1), default=None,
                                               key=lambda g: g["factor"]),
              "gain_upper": min((g for g in gains if g["factor"] > 1), default=None, key=lambda g: g["factor"]),
              "phase_deg": None, "crossover_frequency": None, "delay_margin": None}
    if len(pm):
        delays = [math.radians(p) / w if w > 0 else math.inf for p, w in zip(pm, wgc)]
        worst = int(np.argmin(delays))
        result.update(phase_deg=float(pm[worst]), crossover_frequency=float(wgc[worst]),
                      delay_margin=float(delays[worst]))
        if discrete:
            result["delay_margin_periods"] = float(delays[worst] / loop.dt)
    return result


def balance_controller_filter(p: dict, sample_period: float, input_delay: float, motors_in_design: bool):
    """(the controller, its Kalman filter): what a BalanceController computes at initialisation
    for the body ``p`` (models' parameter names), this sample period and delay; the FMU class's
    own function, on its own defaults for the rest (the noise parameters)."""
    controller = BalanceController(instance_name="design", resources=None)
    values = dict(J_B=p["J_B"], J_W=p["J_W"], mass_moment=models.mass_moment(p), g=p["g"], k_B=p["k_B"],
                  k_W=p["k_W"], k_t=p["k_t"], k_e=p["k_e"], R=p["R"], n_motors=p["n_motors"],
                  sample_period=sample_period, input_delay=input_delay,
                  voltage_law=MOTOR_IN_DESIGN if motors_in_design else BACK_EMF)
    for name, value in values.items():
        setattr(controller, name, value)
    return controller, kalman_model(controller)


def _kalman(p: dict, result: Design, motors_in_design: bool) -> dict:
    """The filter's gain, its covariances, and the estimator poles eig(Ad - Ad M C)."""
    parameters, kalman = balance_controller_filter(p, result.sample_period, result.input_delay, motors_in_design)
    Ad, C, M = np.array(kalman.hold[0]), np.array(kalman.C), np.array(kalman.M)
    n = len(FILTER_STATES)
    estimator = control.ss(Ad - Ad @ M @ C, np.zeros((n, 1)), np.eye(n), np.zeros((n, 1)), result.sample_period)
    return {"states": FILTER_STATES, "measurements": FILTER_MEASUREMENTS,
            "A": kalman.A, "Ad": Ad.tolist(), "C": kalman.C, "Q": kalman.Q, "R": kalman.R, "P": kalman.P,
            "M": kalman.M, "L": (Ad @ M).tolist(), "poles": damping(estimator),
            "noise": {name: getattr(parameters, name) for name in NOISE_PARAMETERS},
            "voltage_law": "motor_in_design" if motors_in_design else "back_emf"}


def _matrix(values) -> list | None:
    return None if values is None else np.asarray(values, dtype=float).tolist()


def _design_part(plant: control.StateSpace, gains) -> dict:
    return {"states": list(plant.state_labels), "A": _matrix(plant.A), "B": _matrix(plant.B),
            "K": _matrix(gains.K), "S": _matrix(gains.S), "poles": damping(closed_loop(plant, gains.K)),
            "margins": margins(loop_at_plant_input(plant, gains.K))}


def analyse(name: str, result: Design, p: dict) -> dict:
    """The design report as one JSON-ready document: the labelled model, the weights, each
    design's gain with its poles and margins, and (for eq. 19's models) the Kalman filter."""
    plant = result.system
    discrete = _design_part(result.discrete_system, result.discrete)
    discrete["blind_poles"] = None if result.blind_poles is None else \
        [[float(z.real), float(z.imag)] for z in result.blind_poles]
    return {"model": name, "method": result.method, "sample_period": result.sample_period,
            "input_delay": result.input_delay, "states": list(plant.state_labels),
            "input": plant.input_labels[0], "output": plant.output_labels[0], "C": _matrix(plant.C),
            "Q": _matrix(result.Q), "R": _matrix(result.R), "controllability_rank": result.controllability_rank,
            "open_loop_poles": damping(plant), "zeros": [[float(z.real), float(z.imag)] for z in plant.zeros()],
            "continuous": _design_part(plant, result.continuous), "discrete": discrete,
            "kalman": _kalman(p, result, name == "reaction-wheel-motor") if name in BALANCED else None}
