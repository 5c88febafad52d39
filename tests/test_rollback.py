"""get/set FMU state: get state, step, set state, step again gives identical outputs, for every FMU,
including state that is not a registered variable (the gyro's random generator and drift, the
motor's current, the body's ground contact)."""

import math

import pytest

from helpers import run
from fmus import FMU_NAMES

CASES = {
    "DCMotor": ({"torque_law": 1}, lambda t: {"U": 8.0 * math.sin(40 * t), "omega": 3.0}),
    "ReactionWheelBody": ({"phi_B": 0.6}, lambda t: {"tau": 0.05 * math.sin(20 * t)}),
    "GyroGimbal": ({"mode": 1}, lambda t: {"tau_G": 0.01 * math.cos(5 * t), "omega_B": 0.4}),
    "PlanarKinematics": ({}, lambda t: {"v_cmd": 1.0, "alpha_cmd": 0.2 * math.sin(3 * t)}),
    "GyroSensor": ({"bias_random_walk": 1.0}, lambda t: {"omega": math.sin(7 * t), "load": 0.3}),
    "Encoder": ({}, lambda t: {"phi": 20 * t}),
    "BalanceController": ({"estimator": 1, "calibration_time": 0.05},
                          lambda t: {"gyro_counts": 595 + int(30 * math.sin(9 * t)), "encoder_count": int(100 * t)}),
    "StateFeedback": ({"sample_period": 0.01}, lambda t: {"phi_B": 0.05 * math.sin(5 * t), "omega_B": 0.1}),
    "GimbalFeedback": ({}, lambda t: {"phi_B": 0.01 * math.sin(5 * t)}),
    "SteeringController": ({"mode": 1}, lambda t: {"x": math.sin(t), "y": t, "v": 1.0, "alpha": 0.1}),
}


def outputs(slave):
    return [v.name for v in slave.model.modelVariables if v.causality == "output"]


SIMULATED = [name for name in FMU_NAMES if name != "NXTRobot"]  # hardware cannot roll back


@pytest.mark.parametrize("name", SIMULATED)
def test_rollback_repeats_the_run_exactly(load, name):
    start_values, inputs = CASES[name]
    slave = load(name, **start_values)
    run(slave, 1e-3, 100, outputs(slave), inputs)
    snapshot = slave.get_state()
    first = run(slave, 1e-3, 300, outputs(slave), inputs)
    slave.set_state(snapshot)
    second = run(slave, 1e-3, 300, outputs(slave), inputs)
    slave.set_state(snapshot)
    third = run(slave, 1e-3, 300, outputs(slave), inputs)
    slave.free_state(snapshot)
    assert first == second == third
    assert first[1][0] != first[1][-1], "the outputs must change during the run"


def test_body_rollback_across_ground_contact(load):
    body = load("ReactionWheelBody", phi_B=1.2)
    snapshot = body.get_state()
    run(body, 1e-3, 400, ["phi_B"])
    assert body.get("on_ground")
    body.set_state(snapshot)
    assert not body.get("on_ground")
    assert body.get("phi_B") == 1.2
