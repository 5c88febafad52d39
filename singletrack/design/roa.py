"""The largest initial lean a closed loop recovers from, by bisection over nonlinear
co-simulations (body + state feedback, with or without the motors).

Saturation models (docs/thesis-errata.md, erratum 9), one physical meaning each:

- ``torque``: the idealised limit, the torque within +-n tau_max (the thesis's 4.4: 0.342 N m
  a motor) at any wheel speed;
- ``back-emf``: the calibrated NXT motors (``fmus/robot.py`` MOTOR) at most at U_max, the
  controller inverting them: the torque they give falls with the wheel's speed, from the
  stall curve's (eq. 43) at rest to none at the no-load speed (eq. 42).

The recoverable set's edge at an initial lean rate (:func:`edge`) is what the phase portrait
of ``singletrack roa`` draws (``roa_portrait.py``); from rest it is :func:`max_recoverable`.
"""

import math

import numpy as np

import cosim
from fmus.robot import STALL_TORQUE, WHEEL_MOTORS

from . import models

SATURATIONS = ("torque", "back-emf")
#: rad either side of a guessed edge that :func:`edge` tries first (the portrait's guesses
#: from the lean from rest are within 4 mrad for lean rates up to 3 rad/s).
GUESS_MARGIN = 0.01


def closed_loop(gain, saturation, motors=WHEEL_MOTORS, horizon=5.0, body=None, sample_period=0.0,
                angle=0.0, rate=0.0, torque_limit=None) -> dict:
    """The closed loop from lean ``angle`` (rad) and lean rate ``rate`` (rad/s), the wheel at
    rest, with ``motors`` NXT motors on the wheel, as a scenario mapping (what ``singletrack
    roa`` runs); the feedback's torque limit is ``torque_limit`` N m, by default the motors'
    (n 0.342 N m)."""
    k = [float(value) for value in gain]
    components = {
        "body": {"fmu": "ReactionWheelBody", "parameters": dict(body or {}),
                 "start": {"phi_B": float(angle), "omega_B": float(rate), "tau_ext": 0.0, "v": 0.0, "alpha": 0.0,
                           "alpha_dot": 0.0}},
        "feedback": {"fmu": "StateFeedback", "parameters": {
            "K_omega_B": k[0], "K_phi_B": k[1], "K_omega_W": k[2], "tau_max": motors * STALL_TORQUE if torque_limit is None else torque_limit,
            "n_motors": motors, "voltage_law": "torque", "sample_period": float(sample_period)}},
    }
    connections = ["body.omega_B -> feedback.omega_B", "body.phi_B -> feedback.phi_B",
                   "body.omega_W -> feedback.omega_W"]
    if saturation == "torque":
        connections.append("feedback.tau -> body.tau")
    else:
        components["motor"] = {"fmu": "DCMotor", "parameters": {"torque_law": "dc", "n_motors": motors}}
        components["feedback"]["parameters"]["voltage_law"] = "back_emf"
        connections += ["feedback.U -> motor.U", "motor.tau -> body.tau", "body.omega_rel -> motor.omega"]
    return {"name": "roa", "components": components, "connections": connections,
            "experiment": {"stop": horizon, "step": 0.001}, "algorithm": "jacobi",
            "record": {"variables": ["body.phi_B", "body.omega_B", "body.on_ground", "feedback.tau"],
                       "decimation": 10}}


def recovered(results) -> bool:
    """True if a run brought the body back within 0.01 rad over its last second, never
    touching ground (a run ends when the body does)."""
    data = results.data
    if results.summary["status"] == "stopped" or data["body.on_ground"].any():
        return False
    last_second = data["time"] >= data["time"][-1] - 1.0
    return bool(np.abs(data["body.phi_B"][last_second]).max() < 0.01)


def _standing(t, execution) -> bool:
    """Go on while the body is off the ground: a body on the ground has not recovered."""
    return not execution.latest("body", "on_ground")


def recovers(angle, gain, saturation, **options) -> bool:
    """True if the loop brings the body from ``angle`` back (see :func:`recovered`)."""
    return recovered(cosim.run(closed_loop(gain, saturation, angle=angle, **options), progress=False,
                               step_finished=_standing))


def static_bound(motors=WHEEL_MOTORS, body=None) -> float:
    """The largest lean, rad, at which n tau_max holds the body against gravity:
    asin(n tau_max / (M g)) (the ``torque`` saturation's edge from rest)."""
    p = models.parameters(body)
    return math.asin(min(1.0, motors * STALL_TORQUE / (p["g"] * models.mass_moment(p))))


def neutral_lean(gain, rate) -> float:
    """The lean at which the feedback starts at zero torque at lean rate ``rate`` (the wheel at
    rest): K_omega_B rate + K_phi_B phi = 0, the middle of the recoverable band."""
    return -float(gain[0]) * rate / float(gain[1])


def max_recoverable(gain, saturation, tolerance=1e-4, **options) -> float:
    """The largest recoverable initial lean from rest, rad, to ``tolerance``."""
    return edge(gain, saturation, tolerance=tolerance, **options)["lean"]


def edge(gain, saturation, rate=0.0, side=1, tolerance=1e-4, guess=None, **options) -> dict:
    """The edge of the recoverable set at initial lean rate ``rate`` (rad/s, the wheel at rest)
    on ``side`` (+1: the largest initial lean, -1: the smallest), rad, to ``tolerance``: a
    bisection from the neutral lean (:func:`neutral_lean`, 0 from rest) towards the ground,
    over runs of one prepared system; with a ``guess`` beyond the neutral lean, between
    ``GUESS_MARGIN`` either side of it if those bracket the edge. Returns the ``lean`` (None if the neutral lean falls),
    and the ``recovered`` and the ``fell`` trajectory: the runs from the bracket's two ends."""
    runs = {True: None, False: None}
    with cosim.prepare(closed_loop(gain, saturation, rate=rate, **options)) as loop:
        def recovers_from(angle):
            results = loop.run(set_values={"body.phi_B": angle}, progress=False, step_finished=_standing)
            runs[recovered(results)] = _trajectory(results)
            return recovered(results)
        low, high = neutral_lean(gain, rate), side * (math.pi / 2 - 0.01)
        if guess is not None and side * (guess - low) > GUESS_MARGIN:  # a guess on its side of the neutral lean
            near, far = guess - side * GUESS_MARGIN, guess + side * GUESS_MARGIN
            if recovers_from(near):
                low, high = (far, high) if recovers_from(far) else (near, far)
            else:
                high = near
        if runs[True] is None and not recovers_from(low):
            return {"lean": None, "recovered": None, "fell": runs[False]}
        while abs(high - low) > tolerance:
            middle = 0.5 * (low + high)
            if recovers_from(middle):
                low = middle
            else:
                high = middle
    return {"lean": low, "recovered": runs[True], "fell": runs[False]}


def _trajectory(results) -> dict:
    """A run's path in the (phi_B, omega_B) plane, rad and rad/s, to 1e-5."""
    return {name: np.round(results.data[f"body.{name}"], 5).tolist() for name in ("phi_B", "omega_B")}
