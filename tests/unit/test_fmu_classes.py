"""The FMU classes instantiated in this process (no FMU built), driven through the same
Fmi2Slave calls pythonfmu's C wrapper makes, against closed forms and scipy."""

import math

import numpy as np
import pytest
from pythonfmu import Boolean, Integer, Real, String
from pythonfmu.enums import Fmi2Status
from scipy.integrate import solve_ivp

from fmus.dc_motor import DCMotor
from fmus.encoder import Encoder
from fmus.planar_kinematics import PlanarKinematics
from fmus.reaction_wheel_body import ReactionWheelBody


class InProcess:
    """One instance of an FMU class: start values set in initialisation mode, then stepped."""

    def __init__(self, cls, **start_values):
        self.slave = cls(instance_name="unit", resources=None)
        self.refs = {v.name: v for v in self.slave.vars.values()}
        self.time = 0.0
        self.slave.setup_experiment(0.0, None, None)
        self.slave.enter_initialization_mode()
        self.set(**start_values)
        self.slave.exit_initialization_mode()

    def _call(self, action, name, *value):
        var = self.refs[name]
        for kind, suffix in ((Real, "real"), (Integer, "integer"), (Boolean, "boolean"), (String, "string")):
            if isinstance(var, kind):
                return getattr(self.slave, f"{action}_{suffix}")([var.value_reference], *value)
        raise TypeError(name)

    def set(self, **values):
        for name, value in values.items():
            self._call("set", name, [value])

    def get(self, name):
        return self._call("get", name)[0]

    def step(self, h, count=1):
        for _ in range(count):
            assert self.slave.do_step(self.time, h) is True, self.errors()
            self.time += h

    def errors(self):
        return [m.msg for m in self.slave.log_queue if m.status >= Fmi2Status.error]


# --- DC motor (fmus/dc_motor.py; the calibrated NXT motor) -------------------------------------

U_MAX = 8.17


def constants(motor):
    return {name: motor.get(name) for name in ("k_e", "k_t", "R", "c3", "L")}


def current_by_roots(voltage, speed, p):
    """The one real root i of c3 k_t^3 i^3 + R i - (U - k_e w) = 0, by numpy."""
    roots = np.roots([p["c3"] * p["k_t"] ** 3, 0.0, p["R"], -(voltage - p["k_e"] * speed)])
    real = roots[np.abs(roots.imag) < 1e-9].real
    assert len(real) == 1
    return real[0]


@pytest.mark.parametrize("voltage, speed", [(6.0, 0.0), (6.0, 5.0), (-3.0, 2.0), (2.0, -4.0)])
def test_dc_motor_quasi_static_torque(voltage, speed):
    motor = InProcess(DCMotor)
    p = constants(motor)
    motor.set(U=voltage, omega=speed)
    current = current_by_roots(voltage, speed, p)
    assert motor.get("i") == pytest.approx(current, rel=1e-10)
    assert motor.get("tau") == pytest.approx(p["k_t"] * current, rel=1e-10)
    assert motor.errors() == []


def test_dc_motor_by_hand_without_the_drop():
    motor = InProcess(DCMotor, c3=0.0, R=5.0, k_t=0.5, k_e=0.5)
    motor.set(U=5.0, omega=0.0)
    assert motor.get("i") == pytest.approx(1.0, rel=1e-12)  # 5 V / 5 Ohm
    assert motor.get("tau") == pytest.approx(0.5, rel=1e-12)
    motor.set(omega=10.0)
    assert motor.get("tau") == 0.0, "the no-load speed U / k_e"


def test_dc_motor_gear_friction_and_two_motors():
    motor = InProcess(DCMotor, gear_ratio=2.0, b=0.01, n_motors=2)
    p = constants(motor)
    motor.set(U=6.0, omega=1.5)
    w_m = 2.0 * 1.5
    tau_m = p["k_t"] * current_by_roots(6.0, w_m, p) - 0.01 * w_m
    assert motor.get("tau") == pytest.approx(2 * 2.0 * tau_m, rel=1e-10)


def test_dc_motor_saturates_the_voltage():
    motor = InProcess(DCMotor)
    p = constants(motor)
    motor.set(U=20.0, omega=0.0)
    assert motor.get("U_applied") == U_MAX
    assert motor.get("tau") == pytest.approx(p["k_t"] * current_by_roots(U_MAX, 0.0, p), rel=1e-10)
    motor.set(U=-20.0)
    assert motor.get("U_applied") == -U_MAX


def test_dc_motor_at_stall_is_eq43():
    motor = InProcess(DCMotor)
    for voltage in (0.5, 3.0, 8.17, -4.0):
        motor.set(U=voltage, omega=0.0)
        tau = motor.get("tau")
        assert 48.6606 * tau ** 3 + 18.6752 * tau == pytest.approx(voltage, rel=1e-9)


def test_dc_motor_with_inductance_rises_exponentially_without_the_drop():
    motor = InProcess(DCMotor, torque_law=1, c3=0.0)
    p = constants(motor)
    motor.set(U=8.0, omega=3.0)
    steady = (8.0 - p["k_e"] * 3.0) / p["R"]
    assert motor.get("i") == 0.0, "the current starts at zero"
    for count in range(1, 6):
        motor.step(2e-4)
        expected = steady * (1.0 - math.exp(-count * 2e-4 * p["R"] / p["L"]))  # L di/dt = U - k_e w - R i
        assert motor.get("i") == pytest.approx(expected, rel=1e-12)


def test_dc_motor_refuses_a_bad_parameter_at_the_first_step():
    motor = InProcess(DCMotor, R=-1.0)
    assert any("parameter R = -1.0 Ohm is out of range" in m for m in motor.errors())
    assert motor.slave.do_step(0.0, 1e-3) is False


def test_a_non_finite_input_refuses_steps_until_it_is_finite_again():
    motor = InProcess(DCMotor)
    motor.set(U=float("nan"), omega=float("inf"))
    assert motor.slave.do_step(0.0, 1e-3) is False
    assert motor.errors()[-1].endswith("input U is not finite at t=0.0 s")
    motor.set(U=1.0)
    assert motor.slave.do_step(0.0, 1e-3) is False
    assert motor.errors()[-1].endswith("input omega is not finite at t=0.0 s")
    motor.set(omega=2.0)
    motor.step(1e-3)


def test_a_value_reference_of_another_type_is_named_in_the_error():
    motor = InProcess(DCMotor)
    n_motors = motor.refs["n_motors"].value_reference
    assert math.isnan(motor.slave.get_real([n_motors])[0])
    assert f"value reference {n_motors} is not a Real variable" in motor.errors()[-1]


def test_a_key_error_inside_a_getter_is_reported_as_it_is():
    motor = InProcess(DCMotor)
    tau = motor.refs["tau"].value_reference
    motor.slave._accessors[Real][0][tau] = lambda: {}["missing"]  # a getter's own fault
    assert math.isnan(motor.slave.get_real([tau])[0])
    assert "KeyError('missing')" in motor.errors()[-1] and "is not a Real" not in motor.errors()[-1]


# --- Reaction-wheel body (fmus/reaction_wheel_body.py, Table 4 defaults) ---------------------

BODY = dict(J_B=0.0400, J_W=0.0092, m_B=1.0, m_W=1.1, l_1=0.1090, k_B=0.4000, k_W=2.1756e-5, g=9.8067)


def lean_dynamics(tau, tau_ext=0.0, p=BODY):
    """Eq. 9 as the module's docstring writes it, without steering."""
    M = p["m_B"] * p["l_1"] + p["m_W"] * p["l_1"]

    def f(t, x):
        phi_B, omega_B, omega_W, phi_W = x
        body = M * p["g"] * math.sin(phi_B) - tau + p["k_W"] * omega_W - (p["k_W"] + p["k_B"]) * omega_B + tau_ext
        wheel = tau - p["k_W"] * (omega_W - omega_B)
        return [omega_B, body / p["J_B"], wheel / p["J_W"], omega_W]
    return f


@pytest.mark.parametrize("phi0, tau", [(0.1, 0.0), (-0.05, 0.02), (0.0, 0.05)])
def test_reaction_wheel_body_free_fall_matches_scipy(phi0, tau):
    body = InProcess(ReactionWheelBody, phi_B=phi0)
    body.set(tau=tau)
    times = np.arange(1, 11) * 0.03
    sol = solve_ivp(lean_dynamics(tau), (0.0, times[-1]), [phi0, 0.0, 0.0, 0.0], method="DOP853",
                    rtol=1e-12, atol=1e-14, t_eval=times)
    for k in range(len(times)):
        body.step(0.01, 3)
        got = [body.get(n) for n in ("phi_B", "omega_B", "omega_W", "phi_W")]
        np.testing.assert_allclose(got, sol.y[:, k], rtol=1e-8, atol=1e-11)
        assert body.get("omega_rel") == pytest.approx(got[2] - got[1], abs=1e-15)
        assert body.get("phi_rel") == pytest.approx(got[3] - got[0], abs=1e-15)
    assert body.get("on_ground") is False


def rk4_step(derivative, state, h):
    """One classical Runge-Kutta step, generic: the reference for the FMUs' written-out ones."""
    k1 = derivative(state)
    k2 = derivative([x + 0.5 * h * k for x, k in zip(state, k1)])
    k3 = derivative([x + 0.5 * h * k for x, k in zip(state, k2)])
    k4 = derivative([x + h * k for x, k in zip(state, k3)])
    return [x + h / 6.0 * (a + 2.0 * b + 2.0 * c + d) for x, a, b, c, d in zip(state, k1, k2, k3, k4)]


def test_reaction_wheel_body_written_out_rk4_is_the_generic_rk4_on_eq9():
    """The body's RK4, written out for speed, against the generic RK4 above stepping eq. 9
    with the steering forcing (as the module's docstring writes it), torques and a turn."""
    p, v, alpha, alpha_dot, tau, tau_ext = {**BODY, "l_2": -0.03, "a": 0.2, "b": 0.1}, 0.8, 0.1, -0.2, 0.03, 0.01
    M = p["m_B"] * p["l_1"] + p["m_W"] * (p["l_1"] + p["l_2"])

    def eq9(x):
        phi_B, omega_B, omega_W, _ = x
        steer = M * (v * v / p["a"] * alpha * math.cos(phi_B) + p["b"] * v / p["a"] * alpha_dot)
        body = (M * p["g"] * math.sin(phi_B) - tau - steer + p["k_W"] * omega_W
                - (p["k_W"] + p["k_B"]) * omega_B + tau_ext)
        return [omega_B, body / p["J_B"], (tau - p["k_W"] * (omega_W - omega_B)) / p["J_W"], omega_W]

    body = InProcess(ReactionWheelBody, phi_B=0.05, l_2=p["l_2"], a=p["a"], b=p["b"])
    body.set(v=v, alpha=alpha, alpha_dot=alpha_dot, tau=tau, tau_ext=tau_ext)
    state = (0.05, 0.0, 0.0, 0.0)
    for _ in range(600):
        body.step(1e-3)
        state = rk4_step(eq9, state, 1e-3)
        got = [body.get(n) for n in ("phi_B", "omega_B", "omega_W", "phi_W")]
        np.testing.assert_allclose(got, state, rtol=1e-13, atol=1e-15)
    assert abs(state[0]) > 0.1  # it fell: the comparison covered a large motion


def test_reaction_wheel_body_lies_down_at_phi_ground():
    body = InProcess(ReactionWheelBody, phi_B=1.2)
    body.step(0.01, 100)
    assert body.get("phi_B") == math.pi / 2
    assert (body.get("omega_B"), body.get("omega_W")) == (0.0, 0.0)
    assert body.get("on_ground") is True


def test_reaction_wheel_body_held_wheel_spins_up_as_a_first_order_lag():
    body = InProcess(ReactionWheelBody, phi_B=0.2)
    body.set(held=True, tau=0.01)
    body.step(0.01, 50)
    k_W, J_W = BODY["k_W"], BODY["J_W"]
    t = 0.5
    assert body.get("phi_B") == 0.2 and body.get("omega_B") == 0.0
    # J_W w' = tau - k_W w from rest
    assert body.get("omega_W") == pytest.approx(0.01 / k_W * (1 - math.exp(-k_W * t / J_W)), rel=1e-10)
    # its integral
    expected_angle = 0.01 / k_W * (t - J_W / k_W * (1 - math.exp(-k_W * t / J_W)))
    assert body.get("phi_W") == pytest.approx(expected_angle, rel=1e-8)


# --- Encoder (fmus/encoder.py) ---------------------------------------------------------------

@pytest.mark.parametrize("degrees, count", [(0.0, 0), (10.5, 10), (7.0, 7), (359.999, 359), (360.0, 360),
                                             (-0.5, -1), (-1.0, -1), (-1.5, -2), (720.25, 720)])
def test_encoder_counts_whole_degrees_rounded_down(degrees, count):
    encoder = InProcess(Encoder)
    encoder.set(phi=math.radians(degrees))
    assert encoder.get("count") == count
    assert encoder.get("angle") == pytest.approx(count * 2 * math.pi / 360, abs=1e-15)


def test_encoder_resolution_is_a_parameter():
    encoder = InProcess(Encoder, counts_per_revolution=4)
    encoder.set(phi=math.pi * 0.99)  # 1.98 quarter turns
    assert encoder.get("count") == 1
    assert encoder.get("angle") == pytest.approx(math.pi / 2)
    encoder.step(0.001)
    assert encoder.get("count") == 1, "no dynamics: stepping changes nothing"


# --- Planar kinematics (fmus/planar_kinematics.py) --------------------------------------------

@pytest.mark.parametrize("alpha", [0.3, -0.2])
def test_planar_kinematics_drives_a_circle_of_radius_a_over_tan_alpha(alpha):
    car = InProcess(PlanarKinematics, alpha=alpha)
    car.set(alpha_cmd=alpha, v_cmd=1.5)
    radius = 0.25 / math.tan(alpha)  # signed: the centre is at (0, radius)
    assert car.get("yaw_rate") == pytest.approx(1.5 * math.tan(alpha) / 0.25)
    for _ in range(20):
        car.step(0.05)
        theta = 1.5 * car.time / radius
        assert car.get("theta") == pytest.approx(theta, rel=1e-9)
        assert car.get("x") == pytest.approx(radius * math.sin(theta), abs=1e-9)
        assert car.get("y") == pytest.approx(radius * (1 - math.cos(theta)), abs=1e-9)
        assert math.hypot(car.get("x"), car.get("y") - radius) == pytest.approx(abs(radius), rel=1e-9)
    assert car.get("alpha") == alpha and car.get("alpha_dot") == 0.0


def test_planar_kinematics_written_out_rk4_is_the_generic_rk4_on_eq35():
    """Eq. 35 with the servo (as the module's docstring writes it) through the generic RK4,
    the servo turning from full lock to full lock while the robot drives."""
    a, T, rate_max, lock, v = 0.25, 0.05, 3.0, 0.6, 1.2
    car = InProcess(PlanarKinematics)
    state = [0.0, 0.0, 0.0, 0.0]
    for k in range(400):
        command = 1.0 if (k // 100) % 2 == 0 else -1.0  # beyond the lock: rate- and lock-limited

        def eq35(x):
            servo = min(max((min(max(command, -lock), lock) - x[3]) / T, -rate_max), rate_max)
            return [v * math.cos(x[2]), v * math.sin(x[2]), v / a * math.tan(x[3]), servo]

        car.set(v_cmd=v, alpha_cmd=command)
        car.step(1e-3)
        state = rk4_step(eq35, state, 1e-3)
        np.testing.assert_allclose([car.get(n) for n in ("x", "y", "theta", "alpha")], state, rtol=1e-13, atol=1e-15)
    assert abs(state[2]) > 0.2  # it turned


def test_planar_kinematics_steering_rate_limit_and_lock():
    car = InProcess(PlanarKinematics)
    car.set(alpha_cmd=0.5)  # (0.5 - 0) / 0.05 = 10 rad/s wanted, 3 rad/s allowed
    assert car.get("alpha_dot") == 3.0
    car.step(0.1)
    assert car.get("alpha") == pytest.approx(0.3, abs=1e-12), "0.1 s at 3 rad/s"
    car.set(alpha_cmd=1.0)  # beyond the lock of 0.6 rad
    car.step(0.5, 4)
    assert car.get("alpha") == pytest.approx(0.6, abs=1e-9)
    assert (car.get("x"), car.get("y")) == (0.0, 0.0), "standing still"
