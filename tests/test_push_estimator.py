"""The BalanceController's Kalman filter on scenarios/push_while_balancing.yaml: with its
lean-torque disturbance state a 0.3 N m push is not read as gyro bias, against the body FMU's
true lean; the same filter without the state (disturbance_torque near 0) errs twice as much."""

import numpy as np
import pytest

from cosim import run as run_scenario
from fmus.robot import GYRO
from helpers import cosim_root

RECORD = ["body.phi_B", "controller.phi_B_hat", "controller.bias_hat", "controller.disturbance_hat", "gyro.offset_actual"]


def _push(tmp_path, **values):
    data = run_scenario(cosim_root() / "scenarios" / "push_while_balancing.yaml", tmp_path, progress=False,
                        plots=False, output=RECORD, set_values=values).data
    pushed = (data["time"] >= 8.0) & (data["time"] < 14.0)
    error = np.abs(data["controller.phi_B_hat"] - data["body.phi_B"])[pushed]
    return data, error


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return {name: _push(tmp_path_factory.mktemp(name), **values) for name, values in
            (("disturbance", {}), ("bias only", {"controller.disturbance_torque": 1e-6}))}


def test_a_push_is_not_read_as_gyro_bias(runs):
    data, error = runs["disturbance"]
    assert error.max() < 0.035 and np.sqrt((error ** 2).mean()) < 0.011
    assert np.median(data["controller.disturbance_hat"][_during(data)]) == pytest.approx(0.3, rel=0.5), "the push seen as a torque"
    assert _bias_read(data) < _true_offset_change(data), "no more bias than the gyro's offset really moved"


def test_without_the_disturbance_state_the_push_becomes_bias_and_lean_error(runs):
    data, error = runs["bias only"]
    _, corrected = runs["disturbance"]
    assert error.max() > 0.045 and error.max() > 1.5 * corrected.max()
    assert _bias_read(data) > 1.2 * _true_offset_change(data)


def _during(data):
    return (data["time"] >= 8.05) & (data["time"] < 8.2)


def _bias_read(data):
    """The largest bias estimate during the push, rad/s."""
    return np.abs(data["controller.bias_hat"][_during(data)]).max()


def _true_offset_change(data):
    """How far the gyro's offset really moved during the push (its motor-current term), rad/s."""
    return np.abs(data["gyro.offset_actual"][_during(data)] - GYRO["offset"]).max() / (180 / np.pi)


def test_a_lasting_disturbance_would_be_unobservable():
    """Why the disturbance decays: as a random walk (no decay) it and a lean offset would look
    the same to the gyro and the encoder, one mode of (A, C) unobservable; decaying, all six are."""
    import control
    from fmus.balance_controller import BalanceController, kalman_model
    filter_ = kalman_model(BalanceController(instance_name="observability", resources=None))
    A, C = np.array(filter_.A), np.array(filter_.C)
    assert np.linalg.matrix_rank(control.obsv(A, C)) == 6
    A[5, 5] = 0.0
    assert np.linalg.matrix_rank(control.obsv(A, C)) == 5
