"""Numerical linearisation of the nonlinear FMUs around an equilibrium.

The state derivative is measured through the FMU: from a state, a step of length h gives
``(x(h) - x) / h``, made second-order accurate by Richardson extrapolation over h and 2h.
Central differences over the states (a fresh instance per perturbed start value) and over
the inputs (one instance, rolled back with get/set FMU state between perturbations) give
the Jacobians. Compositions of FMUs (the gyroscope on the body) are linearised by the
chain rule over the FMUs' own Jacobians.
"""

import control
import numpy as np

from fmus.build import fmu_path

from cosim.slave import FmuSlave
from .models import parameters

STEP = 1e-5  # s: the probing step
DELTA = 1e-6  # perturbation of states and inputs


def _derivative(slave, states, inputs: dict):
    """(x(h) - x)/h extrapolated from h and 2h, with ``inputs`` held; the slave is rolled back."""
    start = np.array(slave.get_many(states))
    snapshot = slave.get_state()
    estimates = []
    for h in (STEP, 2 * STEP):
        slave.set_state(snapshot)
        slave.set(inputs)
        slave.step(h)
        estimates.append((np.array(slave.get_many(states)) - start) / h)
    slave.set_state(snapshot)
    slave.free_state(snapshot)
    return 2 * estimates[0] - estimates[1]


def jacobians(name: str, states: list, inputs: list, start_values: dict, input_values: dict):
    """d(state derivative)/d(states) and /d(inputs) of one of our FMUs at an operating point."""
    path = fmu_path(name)
    base = {**start_values, **input_values}
    A = np.zeros((len(states), len(states)))
    for column, state in enumerate(states):
        derivatives = []
        for sign in (1, -1):
            perturbed = {**base, state: base.get(state, 0.0) + sign * DELTA}
            with FmuSlave(path) as slave:
                slave.initialize(start_values=perturbed)
                derivatives.append(_derivative(slave, states, {}))
        A[:, column] = (derivatives[0] - derivatives[1]) / (2 * DELTA)
    B = np.zeros((len(states), len(inputs)))
    with FmuSlave(path) as slave:
        slave.initialize(start_values=base)
        for column, variable in enumerate(inputs):
            value = input_values.get(variable, 0.0)
            plus = _derivative(slave, states, {variable: value + DELTA})
            minus = _derivative(slave, states, {variable: value - DELTA})
            B[:, column] = (plus - minus) / (2 * DELTA)
    return A, B


def output_jacobian(name: str, output: str, variables: list, start_values: dict, input_values: dict):
    """d(output)/d(variables) at an operating point (variables: inputs or states)."""
    path = fmu_path(name)
    row = []
    for variable in variables:
        values = []
        for sign in (1, -1):
            point = {**start_values, **input_values}
            point[variable] = point.get(variable, 0.0) + sign * DELTA
            with FmuSlave(path) as slave:
                slave.initialize(start_values=point)
                values.append(slave.get(output))
        row.append((values[0] - values[1]) / (2 * DELTA))
    return np.array(row)


BODY_STATES = ["omega_B", "phi_B", "omega_W"]


def reaction_wheel(p: dict | None = None) -> control.StateSpace:
    """Eq. 19 measured through ReactionWheelBody.fmu, upright, at rest."""
    p = parameters(p)
    values = _body_parameters(p)
    A, B = jacobians("ReactionWheelBody", BODY_STATES, ["tau"], values, {})
    return control.ss(A, B, [[0, 1, 0]], [[0]])


def reaction_wheel_motor(p: dict | None = None) -> control.StateSpace:
    """Eq. 19 through the DC motors, measured through ReactionWheelBody.fmu and DCMotor.fmu
    (no inductance, n_motors geared): tau = dtau/dU U + dtau/domega omega_rel, the input the
    stall torque v = n k_t U / R."""
    p = parameters(p)
    A, B = jacobians("ReactionWheelBody", BODY_STATES, ["tau"], _body_parameters(p), {})
    motor = {"k_t": p["k_t"], "k_e": p["k_e"], "R": p["R"], "n_motors": p["n_motors"], "torque_law": 0}
    per_volt, per_speed = output_jacobian("DCMotor", "tau", ["U", "omega"], motor, {})
    volts_per_stall_torque = p["R"] / (p["n_motors"] * p["k_t"])
    return control.ss(A + per_speed * B @ np.array([[-1.0, 0.0, 1.0]]), B * per_volt * volts_per_stall_torque,
                      [[0, 1, 0]], [[0]])


def planar(v: float, p: dict | None = None) -> control.StateSpace:
    """Eq. 34 (corrected) measured through ReactionWheelBody.fmu at forward speed ``v``; the
    steering angle is an input of the FMU and a state of the model, with alpha' = alpha_dot."""
    p = parameters(p)
    values = _body_parameters(p)
    A3, B3 = jacobians("ReactionWheelBody", BODY_STATES, ["tau", "alpha", "alpha_dot"], values, {"v": v})
    A = np.zeros((4, 4))
    A[:3, :3], A[:3, 3] = A3, B3[:, 1]
    B = np.zeros((4, 2))
    B[:3, 0], B[:3, 1], B[3, 1] = B3[:, 0], B3[:, 2], 1.0
    return control.ss(A, B, [[0, 1, 0, 0]], [[0, 0]])


def gyroscopic(p: dict | None = None) -> control.StateSpace:
    """Eq. 25 measured through ReactionWheelBody.fmu and GyroGimbal.fmu (kinematic gimbal):
    states [omega_B, phi_B, phi_G], input omega_G."""
    p = parameters(p)
    body = _body_parameters(p)
    A2, B2 = jacobians("ReactionWheelBody", ["omega_B", "phi_B"], ["tau_ext"], body, {})
    gimbal = {"J_S": p["J_S"], "omega_S": p["omega_S"]}
    torque = output_jacobian("GyroGimbal", "tau_lean", ["phi_G", "omega_G_cmd"], gimbal, {})
    A = np.zeros((3, 3))
    A[:2, :2] = A2
    A[:2, 2] = B2[:, 0] * torque[0]
    B = np.zeros((3, 1))
    B[:2, 0], B[2, 0] = B2[:, 0] * torque[1], 1.0
    return control.ss(A, B, [[0, 1, 0]], [[0]])


def _body_parameters(p: dict) -> dict:
    names = ("J_B", "J_W", "m_B", "m_W", "l_1", "l_2", "k_B", "k_W", "g", "a", "b")
    return {name: float(p[name]) for name in names}

