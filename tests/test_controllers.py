"""The controller FMUs: BalanceController (calibration, estimators, law, motor model, fall stop)
and StateFeedback, against closed forms; the maximal recoverable lean against the physics."""

import math

import numpy as np
import pytest

from helpers import run
from fmus.nxt_motor import BACK_EMF, MEASURED, MOTOR_IN_DESIGN
from singletrack.design import models
from singletrack.design.lqr import design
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


def eq43(tau):
    """The thesis's measured stall curve: the voltage of one motor's stall torque."""
    return 48.6606 * tau ** 3 + 18.6752 * tau


@pytest.mark.parametrize("law", [BACK_EMF, MEASURED])
def test_torque_becomes_voltage_through_the_motor_model(load, law):
    """At rest both laws give the stall curve's voltage for the torque of one motor; with the
    wheel turning, back_emf adds k_e omega_rel."""
    c = controller(load, voltage_law=law, K_omega_B=0.0, K_phi_B=-1.0, K_omega_W=0.0, phi_B_initial=0.1,
                   hp_time_constant=1e9, sample_period=0.1)
    c.set({"gyro_counts": 595, "encoder_count": 0})
    assert c.get("tau_cmd") == pytest.approx(0.1)
    assert c.get("U") == pytest.approx(eq43(0.05), rel=1e-9)
    c.step(0.1)
    c.set({"encoder_count": 18})  # pi rad/s relative to the body
    compensation = c.get("k_e") * math.pi if law == BACK_EMF else 0.0
    assert c.get("U") == pytest.approx(eq43(c.get("tau_cmd") / 2) + compensation, rel=1e-9)


def test_torque_and_voltage_limits(load):
    c = controller(load, K_phi_B=-100.0, phi_B_initial=0.3, tau_max=2.0)
    c.set({"gyro_counts": 595})
    assert c.get("U") == pytest.approx(8.17), "the voltage limit binds first"
    assert eq43(c.get("tau_cmd") / 2) == pytest.approx(8.17), "the stall torque the limited voltage gives"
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
    too) let the robot fall, or (the filter's disturbance state taking up the mismatch) swing by
    several degrees without settling."""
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
        assert _lost(lean, fallen)


def test_at_150_ms_the_motors_belong_in_the_design(load):
    """Body and the two motors, a 150 ms loop without delay: the torque design with back-EMF
    compensation once a period (voltage_law back_emf) loses the robot, as the wheel's speed
    changes within the period (it falls, or swings: see _lost); the design with the motors in the model (voltage_law
    motor_in_design, reaction-wheel-motor) balances."""
    p = models.parameters()
    torque = design(models.reaction_wheel(p), Q=[1, 100, 0.01], R=[1], sample_period=0.15)
    assert _lost(*_delayed_loop(load, torque, 0.0, period=0.15, law=BACK_EMF, motors=True))
    motors = design(models.reaction_wheel_motor(p), Q=[1, 100, 0.01], R=[1], sample_period=0.15)
    lean, fallen = _delayed_loop(load, motors, 0.0, period=0.15, law=MOTOR_IN_DESIGN, motors=True)
    assert not fallen and np.abs(lean[-100:]).max() < 0.005


def _lost(lean, fallen):
    """The robot fell, or swings by more than 3 deg in the last 2 s without settling (the Kalman
    filter's disturbance state takes up part of a model's mismatch)."""
    return fallen or np.abs(lean[-2000:]).max() > 0.05


def _delayed_loop(load, result, delay, period=0.1, lean=0.0524, duration=8.0, law=BACK_EMF, motors=False):
    """The body's lean every 1 ms, and whether the controller stopped for a fall. The command
    (the torque, or with ``motors`` the voltage of the two motors) reaches the
    plant ``delay`` after each sample."""
    # the discrete gain in its states' order: with an input delay the previous command's last
    gains = dict(zip(("K_omega_B", "K_phi_B", "K_omega_W", "K_u_previous"), result.discrete.K.ravel()))
    c = controller(load, estimator=1, sample_period=period, phi_B_initial=lean, tau_max=0.684, voltage_law=law,
                   input_delay=result.input_delay, **gains)
    body = load("ReactionWheelBody", phi_B=lean)
    motor = load("DCMotor", n_motors=2) if motors else None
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


def test_the_motor_law_gives_the_stall_torque_s_voltage_within_its_limits(load):
    """voltage_law motor_in_design: U is the stall curve's voltage for v / n (eq. 43); v stays
    within +-tau_max of the torque the back-EMF takes (n k_t k_e omega_rel / R), and U within +-U_max."""
    c = controller(load, voltage_law=MOTOR_IN_DESIGN, K_omega_B=0.0, K_phi_B=-2.0, K_omega_W=0.0, phi_B_initial=0.1)
    c.set({"gyro_counts": 595, "encoder_count": 0})
    p = {name: c.get(name) for name in ("k_e", "k_t", "R", "c3")}

    def stall_voltage(v):
        return p["c3"] * (v / 2) ** 3 + p["R"] / p["k_t"] * (v / 2)

    assert c.get("tau_cmd") == pytest.approx(0.2) and c.get("U") == pytest.approx(stall_voltage(0.2))
    spinning = controller(load, voltage_law=MOTOR_IN_DESIGN, K_omega_B=0.0, K_phi_B=-20.0, K_omega_W=0.0,
                          phi_B_initial=0.1, hp_time_constant=1e9, sample_period=0.1, tau_max=0.3)
    spinning.set({"gyro_counts": 595, "encoder_count": 0})
    spinning.step(0.1)
    spinning.set({"encoder_count": 18})  # 18 deg in 0.1 s: the wheel turns at pi rad/s relative to the body
    back_emf = 2 * p["k_t"] * p["k_e"] / p["R"] * math.pi
    assert spinning.get("tau_cmd") == pytest.approx(back_emf + 0.3), "tau_max beyond the back-EMF's"
    assert spinning.get("U") == pytest.approx(stall_voltage(back_emf + 0.3))
    spinning.step(0.1)
    spinning.set({"encoder_count": 108})  # 5 pi rad/s: the voltage limit binds first
    assert spinning.get("U") == pytest.approx(8.17)
    assert stall_voltage(spinning.get("tau_cmd")) == pytest.approx(8.17), "the stall torque U_max gives"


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


def test_on_a_drifting_gyro_the_kalman_filter_keeps_the_robot_up(tmp_path):
    """scenarios/drift_120s.yaml for 50 s: the thesis's high-pass estimator loses its zero and
    the robot falls (at 31.8 s); the Kalman filter follows the drift and the 3-count offset step
    at 40 s (which its disturbance state first takes partly for a push), and the lean error stays small."""
    from cosim import run as run_scenario
    from helpers import cosim_root
    data = run_scenario(cosim_root() / "scenarios" / "drift_120s.yaml", tmp_path, stop_time=50.0,
                        progress=False).data
    assert data["body_hp.on_ground"].any(), "the high-pass estimator drifts until the robot falls"
    assert not data["body_kf.on_ground"].any()
    released = data["time"] > 5.5
    error = np.abs(data["body_kf.phi_B"] - data["controller_kf.phi_B_hat"])[released]
    assert error.max() < 0.06 and np.sqrt((error ** 2).mean()) < 0.015


def test_a_robot_moved_during_calibration_is_refused(load):
    held = load("BalanceController", calibration_time=0.5)
    run(held, 0.01, 60, ["U"], lambda t: {"gyro_counts": 600 + (1 if round(t * 100) % 2 else -1)})  # spread 1
    assert not held.get("calibrating")
    moved = load("BalanceController", calibration_time=0.5)
    with pytest.raises(FmuError, match=r"moved during the gyro calibration \(spread 7\.\d counts > "
                                       r"calibration_max_spread 5\); hold it still"):
        run(moved, 0.01, 60, ["U"], lambda t: {"gyro_counts": 600 + round(10 * math.sin(2 * math.pi * 2 * t))})
    assert moved.get("U") == 0.0
