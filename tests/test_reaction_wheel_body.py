"""The body FMU against scipy's solution of thesis eq. 9 (with erratum 6's steering term)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from helpers import run

J_B, J_W, M_B, M_W, L1, L2 = 0.04, 0.0092, 1.0, 1.1, 0.109, 0.0
K_B, K_W, G, A, B = 0.4, 2.1756e-5, 9.8067, 0.25, 0.12
MASS_MOMENT = M_B * L1 + M_W * (L1 + L2)
STATES = ["phi_B", "omega_B", "omega_W", "phi_W"]


def eq9(tau=0.0, tau_ext=0.0, v=0.0, alpha=0.0, alpha_dot=0.0):
    """Right-hand side of eq. 9 in the states (phi_B, omega_B, omega_W, phi_W)."""
    def rhs(t, x):
        phi_B, omega_B, omega_W, _ = x
        steer = MASS_MOMENT * (v * v / A * alpha * math.cos(phi_B) + B * v / A * alpha_dot)
        domega_B = (MASS_MOMENT * G * math.sin(phi_B) - tau - steer + K_W * omega_W
                    - (K_W + K_B) * omega_B + tau_ext) / J_B
        domega_W = (tau - K_W * (omega_W - omega_B)) / J_W
        return [omega_B, domega_B, domega_W, omega_W]
    return rhs


def reference(x0, times, **inputs):
    """scipy's solution, with the body lying (rates zero) after it reaches pi/2."""
    ground = lambda t, x: abs(x[0]) - math.pi / 2  # noqa: E731
    ground.terminal = True
    sol = solve_ivp(eq9(**inputs), (times[0], times[-1]), x0, method="DOP853", rtol=1e-12,
                    atol=1e-14, dense_output=True, events=ground)
    contact = sol.t_events[0][0] if len(sol.t_events[0]) else math.inf
    rows = []
    for t in times:
        if t < contact:
            rows.append(sol.sol(t))
        else:
            lying = sol.sol(contact)
            rows.append([math.copysign(math.pi / 2, lying[0]), 0.0, 0.0, lying[3]])
    return np.array(rows), contact


def test_fall_without_torque_matches_scipy(load):
    body = load("ReactionWheelBody", phi_B=0.05)
    times, rows = run(body, 1e-3, 2000, STATES)
    expected, contact = reference([0.05, 0.0, 0.0, 0.0], times)
    error = np.abs(np.array(rows)[:, 0] - expected[:, 0]).max()
    print(f"fall from 0.05 rad, 1 ms, 2 s: max |phi_B error| = {error:.2e} rad (contact at {contact:.4f} s)")
    assert 0.5 < contact < 1.5, "the body must reach the ground inside the run"
    assert error <= 1e-6


def test_torque_and_steering_forcing_match_scipy(load):
    inputs = dict(tau=0.02, tau_ext=-0.01, v=1.0, alpha=0.05, alpha_dot=0.2)
    body = load("ReactionWheelBody", phi_B=0.02, omega_B=-0.1)
    times, rows = run(body, 1e-3, 500, STATES, inputs)
    expected, contact = reference([0.02, -0.1, 0.0, 0.0], times, **inputs)
    assert contact > times[-1]
    np.testing.assert_allclose(np.array(rows), expected, rtol=0, atol=1e-8)


def test_step_size_does_not_matter_for_held_inputs(load):
    """Internal substeps: a 50 ms communication step gives the 1 ms answer."""
    coarse = load("ReactionWheelBody", phi_B=0.05)
    fine = load("ReactionWheelBody", phi_B=0.05)
    run(coarse, 0.05, 10, STATES)
    run(fine, 0.001, 500, STATES)
    np.testing.assert_allclose(coarse.get_many(STATES), fine.get_many(STATES), rtol=1e-9, atol=1e-12)


def test_lies_on_the_ground_with_the_wheel_blocked(load):
    body = load("ReactionWheelBody", phi_B=-0.1)
    run(body, 1e-3, 1500, STATES, {"tau": 0.3})
    assert body.get("on_ground")
    assert body.get("phi_B") == pytest.approx(-math.pi / 2, abs=1e-15)
    assert body.get("omega_B") == 0.0 and body.get("omega_W") == 0.0
    wheel_angle = body.get("phi_W")
    run(body, 1e-3, 100, STATES, {"tau": 0.3})
    assert body.get("phi_W") == wheel_angle, "a blocked wheel does not turn"


def test_a_push_stronger_than_gravity_lifts_it(load):
    body = load("ReactionWheelBody", phi_B=math.pi / 2)
    assert body.get("on_ground")
    run(body, 1e-3, 50, STATES, {"tau_ext": -0.9 * MASS_MOMENT * G})
    assert body.get("on_ground"), "a push weaker than gravity leaves it lying"
    run(body, 1e-3, 50, STATES, {"tau_ext": -1.5 * MASS_MOMENT * G})
    assert not body.get("on_ground")
    assert body.get("phi_B") < math.pi / 2


def test_outputs_relative_to_the_body(load):
    body = load("ReactionWheelBody", phi_B=0.05)
    run(body, 1e-3, 200, STATES, {"tau": 0.05})
    phi_B, omega_B, omega_W, phi_W = body.get_many(STATES)
    assert body.get("omega_rel") == pytest.approx(omega_W - omega_B, abs=1e-15)
    assert body.get("phi_rel") == pytest.approx(phi_W - phi_B, abs=1e-15)


def test_hanging_upside_down_swings_without_ground(load):
    """With ground contact off the robot hangs at pi, a stable equilibrium (identification set-up)."""
    body = load("ReactionWheelBody", ground_contact=False, phi_B=math.pi + 0.1)
    times, rows = run(body, 1e-3, 1000, STATES)
    expected, _ = reference([math.pi + 0.1, 0.0, 0.0, 0.0], [times[0], times[-1]])
    assert not body.get("on_ground")
    assert body.get("phi_B") == pytest.approx(expected[-1][0], abs=1e-9)
    assert abs(body.get("phi_B") - math.pi) < 0.1
