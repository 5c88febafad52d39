"""The motor FMU against the closed forms of eq. 1 (di/dt = 0), eq. 1 with L, eq. 42 and eq. 43."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from helpers import run

K_E = K_T = 0.4952
R, L, U_MAX = 5.2628, 0.0047, 8.17


@pytest.mark.parametrize("voltage, speed", [(6.0, 0.0), (6.0, 5.0), (-3.0, 2.0), (8.17, 16.0)])
def test_quasi_static_torque_is_the_closed_form(load, voltage, speed):
    motor = load("DCMotor")
    motor.set({"U": voltage, "omega": speed})
    current = (voltage - K_E * speed) / R
    assert motor.get("i") == pytest.approx(current, rel=1e-12)
    assert motor.get("tau") == pytest.approx(K_T * current, rel=1e-12)


def test_inductance_follows_the_exact_current_rise(load):
    """di/dt = (U - k_e w - R i) / L from i = 0, checked against scipy at 0.1 ms and 10 ms steps."""
    voltage, speed = 8.0, 3.0
    sol = solve_ivp(lambda t, i: [(voltage - K_E * speed - R * i[0]) / L], (0, 0.05), [0.0],
                    rtol=1e-12, atol=1e-15, dense_output=True)
    for step, count in ((1e-4, 500), (1e-2, 5)):
        motor = load("DCMotor", torque_law=1)
        times, rows = run(motor, step, count, ["i", "tau"], {"U": voltage, "omega": speed})
        np.testing.assert_allclose([r[0] for r in rows[1:]], sol.sol(times[1:])[0], rtol=1e-9)
    steady = (voltage - K_E * speed) / R
    assert rows[-1][1] == pytest.approx(K_T * steady, rel=1e-9), "steady state is the DC closed form"


def test_inductance_is_stable_at_any_step(load):
    motor = load("DCMotor", torque_law=1)
    run(motor, 0.5, 4, ["i"], {"U": 8.0, "omega": 0.0})
    assert motor.get("i") == pytest.approx(8.0 / R, rel=1e-12)


def test_measured_characteristic_inverts_eq43(load):
    motor = load("DCMotor", torque_law=2)
    for voltage in (0.0, 0.5, 2.0, 5.0, 8.17, -4.0):
        motor.set({"U": voltage})
        tau = motor.get("tau")
        assert 48.6606 * tau ** 3 + 18.6752 * tau == pytest.approx(voltage, abs=1e-12)
    motor.set({"U": U_MAX})
    assert motor.get("tau") == pytest.approx(0.342, rel=0.02), "thesis 3.2.1: tau_max = 0.342 N m"


def test_voltage_saturates_at_u_max(load):
    motor = load("DCMotor")
    motor.set({"U": 20.0})
    assert motor.get("U_applied") == U_MAX
    assert motor.get("tau") == pytest.approx(K_T * U_MAX / R, rel=1e-12)
    motor.set({"U": -20.0})
    assert motor.get("U_applied") == -U_MAX


def test_no_load_speed_limit_of_eq42(load):
    motor = load("DCMotor", torque_law=2, speed_limit=True)
    no_load = 1.7793 * 8.0 - 0.1545
    motor.set({"U": 8.0, "omega": no_load - 0.01})
    assert motor.get("tau") > 0.3
    motor.set({"omega": no_load + 0.01})
    assert motor.get("tau") == 0.0
    motor.set({"omega": -(no_load + 1.0)})
    assert motor.get("tau") > 0.3, "braking against the motion is not limited"
    assert 1.7793 * U_MAX - 0.1545 == pytest.approx(14.3824, abs=1e-3), "thesis: w_max = 14.3824 rad/s"


def test_gear_ratio_and_motor_count(load):
    single = load("DCMotor")
    geared = load("DCMotor", gear_ratio=3.0, n_motors=2)
    single.set({"U": 7.0, "omega": 3.0 * 1.5})
    geared.set({"U": 7.0, "omega": 1.5})
    assert geared.get("tau") == pytest.approx(2 * 3.0 * single.get("tau"), rel=1e-12)
    assert geared.get("i") == pytest.approx(single.get("i"), rel=1e-12)


def test_current_limit(load):
    motor = load("DCMotor", current_limit=True)
    motor.set({"U": 8.0})
    assert motor.get("i") == pytest.approx(0.6)
    assert motor.get("tau") == pytest.approx(K_T * 0.6)
