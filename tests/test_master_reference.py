"""The master against an independent reference: motor + body as one ODE solved by scipy,
and the same system co-simulated at 10, 5, 2, 1 and 0.5 ms with both algorithms.

The robot hangs upside down (a stable swing) while a 1.5 Hz sine of 4 V drives two NXT
motors, with the DC law without inductance (the motor is then a direct feedthrough and
Gauss-Seidel equals Jacobi) and with it (the motor has a state: the algorithms differ).
The co-simulation holds each FMU's inputs over a communication step, so the error falls
with the first power of the step.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import cosim

J_B, J_W, MASS_MOMENT, K_B, K_W, G = 0.04, 0.0092, 2.1 * 0.109, 0.4, 2.1756e-5, 9.8067
#: The NXT motor calibrated to the thesis's curves, from its numbers: back-EMF at eq. 42's
#: no-load speed at U_max, R the slope of eq. 43 at rest, c3 its cubic (a driver drop).
K_E = K_T = 8.17 / (1.7793 * 8.17 - 0.1545)
R, C3, L, N_MOTORS = 18.6752 * K_E, 48.6606, 0.0047, 2
STEPS_MS = (10, 5, 2, 1, 0.5)
# Bounds on max |omega_W error| at 1 ms (omega_W swings to 7 rad/s), from the measured errors
# (0.0128, 0.0128, 0.0046, 0.0304 rad/s) with a margin of about 1.3 to 1.6.
BOUND_AT_1MS = {("gauss-seidel", 0): 0.017, ("jacobi", 0): 0.017,
                ("gauss-seidel", 1): 0.007, ("jacobi", 1): 0.04}

PHI0 = math.pi + 0.05


def scenario(law, step):
    """The hanging body and its two motors, driven by the sine, with torque law ``law`` and a
    communication step of ``step`` s."""
    return {
        "components": {
            "motor": {"fmu": "DCMotor", "parameters": {"n_motors": 2, "torque_law": law}},
            "body": {"fmu": "ReactionWheelBody", "parameters": {"ground_contact": False},
                     "start": {"phi_B": PHI0, "tau_ext": 0, "v": 0, "alpha": 0, "alpha_dot": 0}},
        },
        "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega"],
        "inputs": {"motor.U": {"signal": "sine", "amplitude": 4.0, "frequency": 1.5}},
        "experiment": {"stop": 2.0, "step": step},
        "record": {"variables": ["body.phi_B", "body.omega_W"]},
    }


def voltage(t):
    return 4.0 * math.sin(2 * math.pi * 1.5 * t)


def winding_drop(current):
    """The voltage the motor loses at a current: resistance and driver, R i + c3 (k_t i)^3."""
    return R * current + C3 * (K_T * current) ** 3


def quasi_static(t, x):
    """eq. 9 with the motor's current at di/dt = 0; x = (phi_B, omega_B, omega_W)."""
    free = voltage(t) - K_E * (x[2] - x[1])
    current = brentq(lambda i: winding_drop(i) - free, -5.0, 5.0, xtol=1e-14)
    return body(x, N_MOTORS * K_T * current)


def with_inductance(t, x):
    """eq. 9 with the motor's current as a state; x = (phi_B, omega_B, omega_W, i)."""
    di = (voltage(t) - K_E * (x[2] - x[1]) - winding_drop(x[3])) / L
    return body(x, N_MOTORS * K_T * x[3]) + [di]


def body(x, tau):
    phi_B, omega_B, omega_W = x[:3]
    domega_B = (MASS_MOMENT * G * math.sin(phi_B) - tau + K_W * omega_W - (K_W + K_B) * omega_B) / J_B
    domega_W = (tau - K_W * (omega_W - omega_B)) / J_W
    return [omega_B, domega_B, domega_W]


@pytest.fixture(scope="module")
def references():
    return {0: solve_ivp(quasi_static, (0, 2.0), [PHI0, 0.0, 0.0], method="DOP853", rtol=1e-10,
                         atol=1e-12, dense_output=True),
            1: solve_ivp(with_inductance, (0, 2.0), [PHI0, 0.0, 0.0, 0.0], method="Radau", rtol=1e-10,
                         atol=1e-12, dense_output=True)}


def errors(reference, algorithm, law):
    result = {}
    for step_ms in STEPS_MS:
        data = cosim.run(scenario(law, step_ms / 1000), algorithm=algorithm, progress=False).data
        expected = reference.sol(data["time"])
        result[step_ms] = (np.abs(data["body.phi_B"] - expected[0]).max(),
                           np.abs(data["body.omega_W"] - expected[2]).max())
    return result


@pytest.mark.parametrize("law", [0, 1], ids=["without-inductance", "with-inductance"])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_error_falls_with_the_step_at_first_order(references, algorithm, law):
    table = errors(references[law], algorithm, law)
    print(f"\n{algorithm}, torque_law {law}: step [ms], max |phi_B error| [rad], "
          f"max |omega_W error| [rad/s]")
    for step_ms, (phi, omega) in table.items():
        print(f"  {step_ms:>4}  {phi:.3e}  {omega:.3e}")
    steps = np.log(np.array(STEPS_MS, dtype=float))
    omega_errors = np.log([table[s][1] for s in STEPS_MS])
    phi_errors = np.log([table[s][0] for s in STEPS_MS])
    order_omega = np.polyfit(steps, omega_errors, 1)[0]
    order_phi = np.polyfit(steps, phi_errors, 1)[0]
    print(f"  observed order: omega_W {order_omega:.2f}, phi_B {order_phi:.2f}")
    assert order_omega >= 0.8 and order_phi >= 0.8
    assert table[1][1] < BOUND_AT_1MS[(algorithm, law)]
    assert all(a > b for a, b in zip(omega_errors, omega_errors[1:])), "error must fall at every halving"


def test_the_shipped_scenarios_step_the_motor_before_the_body():
    """With the motor's inductance, Gauss-Seidel is an order of magnitude closer to the
    reference when the motor steps first (the bounds above): every shipped scenario whose
    motor drives a body steps them so."""
    from cosim.scenario import load_scenario
    from cosim.system import build_system
    from ssp_crosscheck import SCENARIOS
    for path in sorted(SCENARIOS.glob("*.yaml")):
        system = build_system(load_scenario(path))
        order = list(system.components)
        for connection in system.connections:
            (source, output), (target, _) = connection.source, connection.target
            if output == "tau" and system.components[source].model.modelName == "DCMotor" and \
                    system.components[target].model.modelName == "ReactionWheelBody":
                assert order.index(source) < order.index(target), (path.name, source, target)
