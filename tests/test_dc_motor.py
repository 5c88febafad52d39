"""The motor FMU against the thesis's measurements of the NXT motor (eq. 42, eq. 43, Table 5's
I_max) and against its own equation, L di/dt = U - k_e w - R i - c3 (k_t i)^3, solved by scipy."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from helpers import run

#: The thesis's measurements, written here from the thesis, not imported.
C3, C1 = 48.6606, 18.6752  # eq. 43: U = c3 tau^3 + c1 tau at stall
S1, S0 = 1.7793, 0.1545  # eq. 42: no-load speed s1 U - s0
U_MAX, I_MAX, TAU_MAX = 8.17, 0.6, 0.342  # Table 5, thesis 3.2.1


@pytest.fixture
def motor(load):
    """One motor with its defaults, and its constants."""
    slave = load("DCMotor")
    return slave, {name: slave.get(name) for name in ("k_e", "k_t", "R", "c3", "L")}


def steady_current(voltage, speed, p):
    """The current of the motor's equation at rest (di/dt = 0), by root finding."""
    drop = voltage - p["k_e"] * speed
    return brentq(lambda i: p["R"] * i + p["c3"] * (p["k_t"] * i) ** 3 - drop, -10.0, 10.0, xtol=1e-15)


def test_stall_torque_follows_eq43_and_the_current_table5(motor):
    slave, _ = motor
    for voltage in (0.5, 2.0, 5.0, 8.0, U_MAX, -4.0):
        slave.set({"U": voltage, "omega": 0.0})
        tau = slave.get("tau")
        assert C3 * tau ** 3 + C1 * tau == pytest.approx(voltage, rel=1e-9), f"stall curve at {voltage} V"
    slave.set({"U": U_MAX, "omega": 0.0})
    assert slave.get("tau") == pytest.approx(TAU_MAX, rel=0.03), "thesis 3.2.1: tau_max 0.342 N m"
    assert slave.get("i") == pytest.approx(I_MAX, rel=0.03), "Table 5: I_max 0.6 A"


def test_no_load_speed_follows_eq42(motor):
    """Where the torque vanishes, against eq. 42: from 4 V up within 1.2 % (eq. 42's offset, a
    friction of 0.005 N m, is in the body's k_W instead), at 8 V and U_max within 0.1 %."""
    slave, _ = motor

    def torque_at(speed, voltage):
        slave.set({"U": voltage, "omega": speed})
        return slave.get("tau")

    for voltage, tolerance in ((4.0, 0.012), (6.0, 0.005), (8.0, 0.001), (U_MAX, 0.001)):
        no_load = brentq(torque_at, 0.0, 30.0, args=(voltage,), xtol=1e-12)
        assert no_load == pytest.approx(S1 * voltage - S0, rel=tolerance), f"no-load speed at {voltage} V"
    slave.set({"U": U_MAX, "omega": 14.3824})
    assert slave.get("tau") == pytest.approx(0.0, abs=1e-4), "thesis: no torque at w_max = 14.3824 rad/s"
    slave.set({"U": U_MAX, "omega": 7.2})
    assert 0.35 < slave.get("tau") / TAU_MAX < 0.65, "the torque falls with speed, about linearly"


@pytest.mark.parametrize("voltage, speed", [(6.0, 0.0), (6.0, 5.0), (-3.0, 2.0), (8.17, 16.0), (1e-4, 0.0)])
def test_quasi_static_current_solves_the_motor_equation(motor, voltage, speed):
    slave, p = motor
    slave.set({"U": voltage, "omega": speed})
    current = steady_current(voltage, speed, p)
    assert slave.get("i") == pytest.approx(current, rel=1e-10)
    assert slave.get("tau") == pytest.approx(p["k_t"] * current, rel=1e-10)


def test_inductance_follows_scipy(load, motor):
    """From i = 0 against scipy at 0.1 ms steps (L/R is 0.44 ms); at 10 ms steps it lands on
    the steady current."""
    _, p = motor
    voltage, speed = 8.0, 3.0

    def di_dt(t, i):
        return [(voltage - p["k_e"] * speed - p["R"] * i[0] - p["c3"] * (p["k_t"] * i[0]) ** 3) / p["L"]]

    sol = solve_ivp(di_dt, (0, 0.05), [0.0], method="Radau", rtol=1e-12, atol=1e-15, dense_output=True)
    slave = load("DCMotor", torque_law=1)
    times, rows = run(slave, 1e-4, 100, ["i"], {"U": voltage, "omega": speed})
    error = np.abs(np.array(rows[1:])[:, 0] - sol.sol(times[1:])[0])
    peak = steady_current(voltage, speed, p)
    assert error.max() < 0.02 * peak, "the chord resistance follows the cubic drop closely"
    slave = load("DCMotor", torque_law=1)
    run(slave, 1e-2, 5, ["i"], {"U": voltage, "omega": speed})
    assert slave.get("i") == pytest.approx(peak, rel=1e-9)


def test_inductance_is_exact_without_the_drop(load, motor):
    _, p = motor
    voltage, speed = 8.0, 3.0
    sol = solve_ivp(lambda t, i: [(voltage - p["k_e"] * speed - p["R"] * i[0]) / p["L"]], (0, 0.01), [0.0],
                    rtol=1e-12, atol=1e-15, dense_output=True)
    slave = load("DCMotor", torque_law=1, c3=0.0)
    times, rows = run(slave, 1e-4, 100, ["i"], {"U": voltage, "omega": speed})
    np.testing.assert_allclose(np.array(rows[1:])[:, 0], sol.sol(times[1:])[0], rtol=1e-9)


def test_inductance_is_stable_at_any_step(load, motor):
    _, p = motor
    slave = load("DCMotor", torque_law=1)
    run(slave, 0.5, 4, ["i"], {"U": 8.0, "omega": 0.0})
    assert slave.get("i") == pytest.approx(steady_current(8.0, 0.0, p), rel=1e-12)


def test_voltage_saturates_at_u_max(motor):
    slave, _ = motor
    slave.set({"U": 20.0, "omega": 0.0})
    assert slave.get("U_applied") == U_MAX
    at_limit = slave.get("tau")
    slave.set({"U": U_MAX})
    assert slave.get("tau") == at_limit
    slave.set({"U": -20.0})
    assert slave.get("U_applied") == -U_MAX


def test_gear_ratio_and_motor_count(load):
    single = load("DCMotor")
    geared = load("DCMotor", gear_ratio=3.0, n_motors=2)
    single.set({"U": 7.0, "omega": 3.0 * 1.5})
    geared.set({"U": 7.0, "omega": 1.5})
    assert geared.get("tau") == pytest.approx(2 * 3.0 * single.get("tau"), rel=1e-12)
    assert geared.get("i") == pytest.approx(single.get("i"), rel=1e-12)


def test_the_step_response_ends_at_eq42s_speed():
    """``motor_step_response``: 8 V on the robot's two motors spins the wheel up to eq. 42's speed."""
    import cosim
    from helpers import cosim_root
    results = cosim.run(cosim_root() / "scenarios" / "motor_step_response.yaml", progress=False)
    assert results.data["body.omega_W"][-1] == pytest.approx(S1 * 8.0 - S0, rel=0.03)

