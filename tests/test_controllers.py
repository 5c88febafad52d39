"""The controller FMUs: BalanceController (calibration, estimators, law, motor model, fall stop)
and StateFeedback, against closed forms; the maximal recoverable lean against the physics."""

import math

import numpy as np
import pytest

from helpers import run
from fmus.motor_inversion import BACK_EMF, MEASURED, MOTOR_IN_DESIGN
from singletrack.design import models
from singletrack.design.lqr import design
from singletrack.design.roa import max_recoverable, recovers
from cosim.slave import FmuError

SENSITIVITY = 180 / math.pi
MASS_MOMENT_G = 2.1 * 0.109 * 9.8067


def controller(load, **parameters):
    return load("BalanceController", **{"calibration_time": 0.0, "gyro_offset": 595.0, **parameters})


def test_calibration_averages_the_offset(load):
    c = load("BalanceController", calibration_time=0.5, hp_time_constant=1e9, gyro_counts=601)
    run(c, 0.01, 49, ["U"], lambda t: {"gyro_counts": 600 + (1 if round(t * 100) % 2 else -1)})
    assert c.get("calibrating") and c.get("U") == 0.0
    run(c, 0.01, 3, ["U"], {"gyro_counts": 600})
    assert not c.get("calibrating")
    assert c.get("omega_B_hat") == pytest.approx(0.0, abs=0.05 / SENSITIVITY)
    run(c, 0.01, 1, ["U"], {"gyro_counts": 657})
    assert c.get("omega_B_hat") == pytest.approx(57 / SENSITIVITY, rel=1e-3)


def test_high_pass_estimator_integrates_the_rate(load):
    c = controller(load, hp_time_constant=1e9, K_omega_B=0.0, K_phi_B=0.0, K_omega_W=0.0, fall_limit=10.0)
    c.set({"gyro_counts": 595 + 57})
    run(c, 0.01, 100, ["phi_B_hat"])
    assert c.get("phi_B_hat") == pytest.approx(101 * 0.01 * 57 / SENSITIVITY, rel=1e-6)


@pytest.mark.parametrize("law, expected", [
    (BACK_EMF, 5.2628 * 0.05 / 0.4952),
    (MEASURED, 48.6606 * 0.05 ** 3 + 18.6752 * 0.05),
])
def test_torque_becomes_voltage_through_the_motor_model(load, law, expected):
    c = controller(load, voltage_law=law, K_omega_B=0.0, K_phi_B=-1.0, K_omega_W=0.0, phi_B_initial=0.1)
    c.set({"gyro_counts": 595, "encoder_count": 0})
    assert c.get("tau_cmd") == pytest.approx(0.1)
    assert c.get("U") == pytest.approx(expected, rel=1e-9)


def test_torque_and_voltage_limits(load):
    c = controller(load, K_phi_B=-100.0, phi_B_initial=0.3, tau_max=2.0)
    c.set({"gyro_counts": 595})
    assert c.get("U") == pytest.approx(8.17), "the voltage limit binds first"
    assert c.get("tau_cmd") == pytest.approx(2 * 0.4952 * 8.17 / 5.2628), "the torque the limited voltage gives"
    relaxed = controller(load, K_phi_B=-100.0, phi_B_initial=0.3, tau_max=0.2)
    relaxed.set({"gyro_counts": 595})
    assert relaxed.get("tau_cmd") == pytest.approx(0.2)


def test_a_fall_stops_the_motors(load):
    c = controller(load, phi_B_initial=0.7)
    c.set({"gyro_counts": 700})
    assert c.get("fallen") and c.get("U") == 0.0
    run(c, 0.01, 10, ["U"], {"gyro_counts": 595})
    assert c.get("fallen") and c.get("U") == 0.0, "the motors stay stopped"


def test_a_demand_held_beyond_the_torque_limit_stops_the_motors(load):
    """Fallen while the gyro was past its range, the robot lies with a lean estimate short of
    fall_limit and the demand beyond tau_max: after saturation_time_limit the motors stop."""
    c = controller(load, hp_time_constant=1e9, K_phi_B=-10.0, phi_B_initial=0.3, saturation_time_limit=0.5)
    times, rows = run(c, 0.01, 60, ["fallen", "U"], {"gyro_counts": 595, "encoder_count": 0})
    stopped = next(t for t, (fallen, _) in zip(times, rows) if fallen)
    assert stopped == pytest.approx(0.5, abs=1e-6) and rows[-1] == [True, 0.0]
    assert all(u > 0.0 for t, (_, u) in zip(times, rows) if t < stopped), "it drove until then"


def test_kalman_filter_finds_a_gyro_bias(load):
    """At rest with the motor off, a constant offset error shows as a bias, not as a lean."""
    c = controller(load, estimator=1, gyro_offset=590.0, K_omega_B=0.0, K_phi_B=0.0, K_omega_W=0.0,
                   bias_random_walk=2.0)
    run(c, 0.01, 3000, ["bias_hat"], {"gyro_counts": 595, "encoder_count": 0})
    assert c.get("bias_hat") == pytest.approx(5 / SENSITIVITY, rel=0.05)
    assert abs(c.get("phi_B_hat")) < 0.02 and abs(c.get("omega_B_hat")) < 0.01


@pytest.mark.parametrize("aware", [True, False], ids=["delay-aware", "delay-blind"])
def test_the_delay_aware_gain_balances_through_the_delay(load, aware):
    """The BalanceController (Kalman filter) on the body FMU, its torque reaching the body 80 ms
    after each 100 ms sample (a Bluetooth link): the gain and filter designed with the delay
    settle from 3 deg; the same weights designed without it (stable without the delay: checked
    too) let the robot fall."""
    system = models.reaction_wheel(models.parameters())
    blind = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.1)
    if aware:
        result = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.1, input_delay=0.08)
        lean, fallen = _delayed_loop(load, result, 0.08)
        assert not fallen and np.abs(lean).max() < 0.08 and np.abs(lean[-100:]).max() < 0.005
    else:
        lean, fallen = _delayed_loop(load, blind, 0.0)
        assert not fallen and np.abs(lean[-100:]).max() < 0.005, "without the delay it balances"
        lean, fallen = _delayed_loop(load, blind, 0.08)
        assert fallen


def test_at_100_ms_the_motors_belong_in_the_design(load):
    """Body and two current-limited DC motors, a 100 ms loop without delay: the torque design
    with back-EMF compensation once a period (voltage_law back_emf) loses the robot, as the wheel's
    speed changes within the period; the design with the motors in the model (voltage_law motor_in_design,
    reaction-wheel-motor) balances."""
    p = models.parameters()
    torque = design(models.reaction_wheel(p), Q=[1, 100, 0.01], R=[1], sample_period=0.1)
    _, fallen = _delayed_loop(load, torque, 0.0, law=BACK_EMF, motors=True)
    assert fallen
    motors = design(models.reaction_wheel_motor(p), Q=[1, 100, 0.01], R=[1], sample_period=0.1)
    lean, fallen = _delayed_loop(load, motors, 0.0, law=MOTOR_IN_DESIGN, motors=True)
    assert not fallen and np.abs(lean[-100:]).max() < 0.005


def _delayed_loop(load, result, delay, period=0.1, lean=0.0524, duration=8.0, law=BACK_EMF, motors=False):
    """The body's lean every 1 ms, and whether the controller stopped for a fall. The command
    (the torque, or with ``motors`` the voltage of two current-limited DC motors) reaches the
    plant ``delay`` after each sample."""
    gains = dict(zip(("K_omega_B", "K_phi_B", "K_omega_W"), result.K_discrete.ravel()))
    c = controller(load, estimator=1, sample_period=period, phi_B_initial=lean, tau_max=0.684, voltage_law=law,
                   K_u_previous=result.K_u_previous, input_delay=result.input_delay, **gains)
    body = load("ReactionWheelBody", phi_B=lean)
    motor = load("DCMotor", n_motors=2, current_limit=True, I_max=0.6906) if motors else None
    h, acting, leans = 0.001, 0.0, []
    for _ in range(round(duration / period)):
        c.set({"gyro_counts": round(595 + SENSITIVITY * body.get("omega_B")),
               "encoder_count": round(math.degrees(body.get("phi_rel")))})
        command = c.get("U" if motors else "tau_cmd")
        for i in range(round(period / h)):
            if i == round(delay / h):
                acting = command
            if motors:
                motor.set({"U": acting, "omega": body.get("omega_rel")})
                motor.step(h)
            body.set({"tau": motor.get("tau") if motors else acting})
            body.step(h)
            leans.append(body.get("phi_B"))
        c.step(period)
    return np.array(leans), c.get("fallen")


def test_the_motor_law_gives_the_stall_torque_s_voltage_within_the_current_limit(load):
    """voltage_law motor_in_design: U = R v / (n k_t); the current limit keeps v - n k_t k_e omega_rel / R
    within +-tau_max, the voltage within +-U_max."""
    c = controller(load, voltage_law=MOTOR_IN_DESIGN, K_omega_B=0.0, K_phi_B=-2.0, K_omega_W=0.0, phi_B_initial=0.1)
    c.set({"gyro_counts": 595, "encoder_count": 0})
    assert c.get("tau_cmd") == pytest.approx(0.2) and c.get("U") == pytest.approx(5.2628 * 0.2 / (2 * 0.4952))
    spinning = controller(load, voltage_law=MOTOR_IN_DESIGN, K_omega_B=0.0, K_phi_B=-20.0, K_omega_W=0.0, phi_B_initial=0.1,
                          hp_time_constant=1e9, sample_period=0.1)
    spinning.set({"gyro_counts": 595, "encoder_count": 0})
    spinning.step(0.1)
    spinning.set({"encoder_count": 36})  # 36 deg in 0.1 s: the wheel turns at 2 pi rad/s relative to the body
    back_emf = 2 * 0.4952 * 0.4952 / 5.2628 * 2 * math.pi
    assert spinning.get("tau_cmd") == pytest.approx(back_emf + 0.684), "the current limit"
    assert spinning.get("U") == pytest.approx(5.2628 * (back_emf + 0.684) / (2 * 0.4952))
    spinning.step(0.1)
    spinning.set({"encoder_count": 108})  # 4 pi rad/s: the voltage limit binds first
    assert spinning.get("U") == pytest.approx(8.17)


@pytest.mark.parametrize("period, delay", [(0.1, 0.0), (0.1, 0.084), (0.1, 0.1), (0.05, 0.037)])
def test_the_filter_s_hold_is_scipy_s(period, delay):
    """The FMU's own (pure Python) delayed hold against singletrack.design's, which uses scipy's expm."""
    from singletrack.design.lqr import delayed_discretisation
    from fmus.balance_controller import delayed_hold
    system = models.reaction_wheel_motor(models.parameters())
    A = np.zeros((5, 5))
    A[:3, :3], A[3] = system.A, [-1.0, 0.0, 1.0, 0.0, 0.0]  # the encoder angle; the bias is constant
    B = np.zeros((5, 1))
    B[:3] = system.B
    ours = delayed_hold(A.tolist(), B.ravel().tolist(), period, delay)
    theirs = delayed_discretisation(A, B, period, delay)
    for mine, reference in zip(ours, theirs):
        np.testing.assert_allclose(np.squeeze(mine), np.squeeze(reference), rtol=1e-12, atol=1e-13)


def test_measured_timing_replaces_the_nominal_one(load):
    """The adapter's measured sample interval and command delay drive the prediction: given the
    nominal values as inputs, a controller without an input_delay estimates what one with it
    does; the high-pass estimator integrates over the measured interval."""
    gains = dict(K_omega_B=-1.5, K_phi_B=-21.0, K_omega_W=-0.24, K_u_previous=0.9, voltage_law=MOTOR_IN_DESIGN,
                 sample_period=0.1, estimator=1, phi_B_initial=0.05)
    nominal = controller(load, input_delay=0.084, **gains)
    measured = controller(load, input_delay=0.0, **gains)
    for k in range(30):
        counts = {"gyro_counts": 595 + (k * 7) % 23 - 11, "encoder_count": 3 * k}
        nominal.set(counts)
        measured.set({**counts, "sample_interval": 0.1, "command_delay": 0.084})
        assert measured.get_many(["phi_B_hat", "omega_W_hat", "U"]) == pytest.approx(
            nominal.get_many(["phi_B_hat", "omega_W_hat", "U"]), rel=1e-9, abs=1e-12)
        nominal.step(0.1)
        measured.step(0.1)
    high_pass = controller(load, hp_time_constant=1e9, K_omega_B=0.0, K_phi_B=0.0, K_omega_W=0.0, fall_limit=10.0)
    high_pass.set({"gyro_counts": 595 + 57, "sample_interval": 0.02})
    run(high_pass, 0.01, 9, ["phi_B_hat"])
    assert high_pass.get("phi_B_hat") == pytest.approx(10 * 0.02 * 57 / SENSITIVITY, rel=1e-6)


def test_state_feedback_law_and_sampling(load):
    f = load("StateFeedback", K_omega_B=-1.0, K_phi_B=-10.0, K_omega_W=-0.1)
    f.set({"omega_B": 0.01, "phi_B": 0.02, "omega_W": 0.5})
    assert f.get("tau") == pytest.approx(0.01 + 0.2 + 0.05)
    f.set({"phi_B": 1.0})
    assert f.get("tau") == pytest.approx(0.342), "limited to tau_max"
    sampled = load("StateFeedback", K_phi_B=-1.0, sample_period=0.01)
    times, rows = run(sampled, 0.001, 30, ["tau"], lambda t: {"phi_B": t})
    changes = [t for t, a, b in zip(times[1:], rows, rows[1:]) if a != b]
    assert changes and all(abs(t / 0.01 - round(t / 0.01)) < 1e-6 for t in changes)


def test_thesis_gain_recovers_7_degrees_and_nothing_beyond_the_torque_bound(tmp_path):
    """Torque limit only: the static bound is asin(tau_max / (M g)); the thesis's 7 deg recovers."""
    bound = math.asin(0.342 / MASS_MOMENT_G)
    assert recovers(0.1222, models.THESIS_GAIN, "torque")
    assert not recovers(bound + 0.002, models.THESIS_GAIN, "torque")
    angle = max_recoverable(models.THESIS_GAIN, "torque", tolerance=1e-3)
    assert bound - 0.005 < angle <= bound


def test_thesis_gain_cannot_hold_against_the_speed_limit(tmp_path):
    """With eq. 42's speed limit the thesis's gain lets the wheel run into it (its wheel-speed
    pole is at -0.0024): it does not recover even from 2 deg; an LQR gain that weighs the wheel
    speed does."""
    ours = [-0.69882, -9.44084, -0.03164]  # LQR Q = diag(0.1, 10, 0.001), R = 1
    assert not recovers(math.radians(2), models.THESIS_GAIN, "speed")
    assert recovers(math.radians(6), ours, "speed")


def test_on_a_drifting_gyro_the_kalman_filter_keeps_the_robot_up(tmp_path):
    """scenarios/drift_120s.yaml for 40 s: the thesis's high-pass estimator loses its zero and
    the robot falls (at 36.8 s); the Kalman filter follows the drift and the lean error stays small."""
    from cosim import run as run_scenario
    from helpers import cosim_root
    data = run_scenario(cosim_root() / "scenarios" / "drift_120s.yaml", tmp_path, stop_time=40.0,
                        progress=False).data
    assert data["body_hp.on_ground"].any(), "the high-pass estimator drifts until the robot falls"
    assert not data["body_kf.on_ground"].any()
    released = data["time"] > 5.5
    error = np.abs(data["body_kf.phi_B"] - data["controller_kf.phi_B_hat"])[released]
    assert error.max() < 0.05 and np.sqrt((error ** 2).mean()) < 0.01


def test_a_robot_moved_during_calibration_is_refused(load):
    held = load("BalanceController", calibration_time=0.5)
    run(held, 0.01, 60, ["U"], lambda t: {"gyro_counts": 600 + (1 if round(t * 100) % 2 else -1)})  # spread 1
    assert not held.get("calibrating")
    moved = load("BalanceController", calibration_time=0.5)
    with pytest.raises(FmuError, match=r"moved during the gyro calibration \(spread 7\.\d counts > "
                                       r"calibration_max_spread 5\); hold it still"):
        run(moved, 0.01, 60, ["U"], lambda t: {"gyro_counts": 600 + round(10 * math.sin(2 * math.pi * 2 * t))})
    assert moved.get("U") == 0.0
