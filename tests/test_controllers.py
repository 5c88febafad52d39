"""The controller FMUs: BalanceController (calibration, estimators, law, motor model, fall stop)
and StateFeedback, against closed forms; the maximal recoverable lean against the physics."""

import math

import numpy as np
import pytest

from conftest import run
from cosim.design import models
from cosim.design.roa import max_recoverable, recovers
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
    (0, 5.2628 * 0.05 / 0.4952),
    (1, 48.6606 * 0.05 ** 3 + 18.6752 * 0.05),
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


def test_kalman_filter_finds_a_gyro_bias(load):
    """At rest with the motor off, a constant offset error shows as a bias, not as a lean."""
    c = controller(load, estimator=1, gyro_offset=590.0, K_omega_B=0.0, K_phi_B=0.0, K_omega_W=0.0,
                   bias_random_walk=2.0)
    run(c, 0.01, 3000, ["bias_hat"], {"gyro_counts": 595, "encoder_count": 0})
    assert c.get("bias_hat") == pytest.approx(5 / SENSITIVITY, rel=0.05)
    assert abs(c.get("phi_B_hat")) < 0.02 and abs(c.get("omega_B_hat")) < 0.01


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
    assert recovers(0.1222, models.THESIS_GAIN, "torque", tmp_path)
    assert not recovers(bound + 0.002, models.THESIS_GAIN, "torque", tmp_path)
    angle = max_recoverable(models.THESIS_GAIN, "torque", tolerance=1e-3)
    assert bound - 0.005 < angle <= bound


def test_thesis_gain_cannot_hold_against_the_speed_limit(tmp_path):
    """With eq. 42's speed limit the thesis's gain lets the wheel run into it (its wheel-speed
    pole is at -0.0024): it does not recover even from 2 deg; an LQR gain that weighs the wheel
    speed does."""
    ours = [-0.69882, -9.44084, -0.03164]  # LQR Q = diag(0.1, 10, 0.001), R = 1
    assert not recovers(math.radians(2), models.THESIS_GAIN, "speed", tmp_path)
    assert recovers(math.radians(6), ours, "speed", tmp_path)


def test_on_a_drifting_gyro_the_kalman_filter_keeps_the_robot_up(tmp_path):
    """scenarios/drift_120s.yaml for 30 s: the thesis's high-pass estimator loses its zero and
    the robot falls; the Kalman filter follows the drift and the lean error stays small."""
    from cosim import run as run_scenario
    from conftest import cosim_root
    data = run_scenario(cosim_root() / "scenarios" / "drift_120s.yaml", tmp_path, stop_time=30.0,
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
