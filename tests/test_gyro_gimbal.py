"""The gimbal FMU: the lean torque law of eq. 20/21 and the torque-driven gimbal (erratum 8)."""

import math

import numpy as np
from scipy.integrate import solve_ivp

from helpers import run

J_S, OMEGA_S, J_G, K_G = 9.0e-4, 800.0, 2e-3, 1e-3
H = J_S * OMEGA_S


def test_kinematic_gimbal_gives_minus_h_omega_cos_phi(load):
    gimbal = load("GyroGimbal")
    times, rows = run(gimbal, 1e-3, 2000, ["phi_G", "tau_lean"], {"omega_G_cmd": 1.5})
    phi, torque = np.array(rows).T
    t = np.array(times)
    np.testing.assert_allclose(phi, 1.5 * t, atol=1e-12)
    np.testing.assert_allclose(torque[1:], -H * 1.5 * np.cos(1.5 * t[1:]), atol=1e-12)


def test_torque_driven_gimbal_matches_scipy(load):
    tau_G, omega_B = 0.01, 0.5

    def rhs(t, x):
        return [x[1], (tau_G + H * omega_B * math.cos(x[0]) - K_G * x[1]) / J_G]

    gimbal = load("GyroGimbal", mode=1)
    times, rows = run(gimbal, 1e-3, 1000, ["phi_G", "omega_G", "tau_lean"],
                      {"tau_G": tau_G, "omega_B": omega_B})
    sol = solve_ivp(rhs, (0, times[-1]), [0.0, 0.0], rtol=1e-12, atol=1e-14, dense_output=True,
                    method="DOP853")
    expected = sol.sol(times)
    result = np.array(rows)
    # RK4 at 1 ms on a 13 rad/s gimbal swing: (13e-3)^4 ~ 3e-8
    np.testing.assert_allclose(result[:, :2], expected.T, atol=1e-7)
    np.testing.assert_allclose(result[:, 2], -H * expected[1] * np.cos(expected[0]), atol=1e-7)


def test_gyroscopic_coupling_is_lossless(load):
    """Without friction or motor torque, the work the body's rate does on the gimbal (through
    the reaction) is the gimbal's kinetic energy; it equals -(work of tau_lean on the body)."""
    gimbal = load("GyroGimbal", mode=1, k_G=0.0)
    omega_B, step = 0.3, 1e-4
    times, rows = run(gimbal, step, 2000, ["omega_G", "tau_lean"], {"omega_B": omega_B})
    omega_G, torque = np.array(rows).T
    work_on_body = np.trapezoid(torque * omega_B, dx=step)
    kinetic = 0.5 * J_G * omega_G[-1] ** 2
    assert kinetic > 1e-4
    assert abs(kinetic + work_on_body) < 1e-6 * kinetic
