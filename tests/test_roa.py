"""The recoverable lean (``singletrack roa``) against the static torque bound, an independent
simulator of the closed loop with the calibrated motors, and the thesis's Fig. 23."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import cosim
from singletrack.design import models, roa
from test_master_reference import C3, K_E, K_T, R, body

MASS_MOMENT_G = 2.1 * 0.109 * 9.8067  # (m_B + m_W) l_1 g, N m
U_MAX, TAU_MAX = 8.17, 0.342
FIG23_RECOVERS, FIG23_FAILS = 0.1222, 0.1369  # rad, thesis Fig. 23 a and b
OURS = [-0.69882, -9.44084, -0.03164]  # LQR Q = diag(0.1, 10, 0.001), R = 1


def test_the_torque_limit_s_bound_is_static_and_follows_the_motors():
    """From rest the torque limit holds the lean while n tau_max > M g sin(phi): the thesis's
    gain reaches that bound with one motor (0.342 N m) and with two."""
    for motors in (1, 2):
        bound = math.asin(motors * TAU_MAX / MASS_MOMENT_G)
        angle = roa.max_recoverable(models.THESIS_GAIN, "torque", tolerance=1e-3, motors=motors)
        assert bound - 0.005 < angle <= bound, motors


def recovers_independently(angle, gain, motors):
    """The closed loop from rest at ``angle`` as one ODE: body (eq. 9), the feedback's torque
    limited to n tau_max, turned into a voltage through the motor's law, limited to U_max, and
    the motors' torque at that voltage; True if the lean is within 0.01 rad over the last
    second of 5 s without reaching the ground."""
    def torque(x):
        omega_rel = x[2] - x[1]
        wanted = np.clip(-np.dot(gain, [x[1], x[0], x[2]]), -motors * TAU_MAX, motors * TAU_MAX) / motors
        voltage = np.clip(C3 * wanted ** 3 + R / K_T * wanted + K_E * omega_rel, -U_MAX, U_MAX)
        free = voltage - K_E * omega_rel
        current = brentq(lambda i: R * i + C3 * (K_T * i) ** 3 - free, -5.0, 5.0, xtol=1e-13)
        return motors * K_T * current

    def on_ground(t, x):
        return abs(x[0]) - math.pi / 2
    on_ground.terminal = True
    sol = solve_ivp(lambda t, x: body(x, torque(x)), (0.0, 5.0), [angle, 0.0, 0.0], events=on_ground,
                    rtol=1e-8, atol=1e-10, max_step=0.01, dense_output=True)
    if sol.t_events[0].size:
        return False
    return bool(np.abs(sol.sol(np.linspace(4.0, 5.0, 201))[0]).max() < 0.01)


@pytest.mark.parametrize("gain, motors", [(models.THESIS_GAIN, 2), (OURS, 1)], ids=["thesis-2-motors", "ours-1-motor"])
def test_the_back_emf_figure_agrees_with_an_independent_simulator(gain, motors):
    angle = roa.max_recoverable(gain, "back-emf", tolerance=5e-4, motors=motors)
    assert 0.05 < angle < math.asin(motors * TAU_MAX / MASS_MOMENT_G) - 0.01, "the motor gives less than its stall torque"
    assert recovers_independently(angle - 0.002, gain, motors)
    assert not recovers_independently(angle + 0.003, gain, motors)


def test_fig23_needs_a_torque_limit_of_k_e_i_max():
    """Fig. 23 (7 deg recovers, 0.1369 rad does not) with the thesis's gain: no motor model does
    it (the motors give less, the 0.342 N m limit more); a torque limit of Table 5's k_e I_max,
    0.297 N m (eq. 45's k_u U_max), does."""
    with cosim.prepare(roa.closed_loop(models.THESIS_GAIN, "torque", motors=1, torque_limit=0.4952 * 0.6)) as prepared:
        outcome = [roa.recovered(prepared.run(set_values={"body.phi_B": angle}, progress=False,
                                              step_finished=roa._standing))
                   for angle in (FIG23_RECOVERS, FIG23_FAILS)]
    assert outcome == [True, False]
    assert roa.recovers(FIG23_FAILS, models.THESIS_GAIN, "torque", motors=1), "0.342 N m: 8 deg recovers"
    for motors in (1, 2):
        assert not roa.recovers(FIG23_RECOVERS, models.THESIS_GAIN, "back-emf", motors=motors), motors

