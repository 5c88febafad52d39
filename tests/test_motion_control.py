"""Motion control (thesis guideline 4): heading steps and circle following while balancing,
with the steering scheduled on the speed and the lean on its square."""

import math

import numpy as np
import pytest

import cosim
from helpers import cosim_root

SCENARIOS = cosim_root() / "scenarios"


@pytest.mark.parametrize("speed", [0.5, 1.0, 1.5])
def test_heading_step_settles_at_the_same_rate_at_any_speed(tmp_path, speed):
    scenario = (SCENARIOS / "heading_step.yaml").read_text().replace(
        "kinematics.v_cmd: {signal: constant, value: 1.0}", f"kinematics.v_cmd: {{signal: constant, value: {speed}}}")
    path = tmp_path / "heading_step.yaml"
    path.write_text(scenario.replace("include: params/", f"include: {SCENARIOS}/params/"))
    data = cosim.run(path, tmp_path / "run", progress=False).data
    assert data["kinematics.x"][np.isclose(data["time"], 2.0)][0] == pytest.approx(2.0 * speed, rel=1e-3)
    t, error = data["time"], data["steering.heading_error"]
    assert error[np.isclose(t, 2.0)][0] == pytest.approx(0.0, abs=1e-9)
    assert error[np.isclose(t, 3.0)][0] > 0.2, "the commanded heading turns by 90 degrees in 1 s"
    late = error[np.isclose(t, 5.0)][0]
    assert abs(late) < 0.1, f"heading error 2 s after the turn at {speed} m/s: {late}"
    assert abs(error[-1]) < 0.01
    assert np.abs(data["body.phi_B"]).max() < 0.5, "the robot stays up"


def test_circle_following_converges_to_the_radius_and_the_balancing_lean(tmp_path):
    data = cosim.run(SCENARIOS / "circle_following.yaml", tmp_path, progress=False).data
    late = data["time"] > 15.0
    assert np.abs(data["steering.radius_error"][late]).max() < 0.02
    alpha = math.atan(0.25 / 2.0)
    assert data["kinematics.alpha"][late].mean() == pytest.approx(alpha, abs=0.005)
    lean = math.atan(1.5 ** 2 * math.tan(alpha) / (9.8067 * 0.25))
    assert data["body.phi_B"][late].mean() == pytest.approx(lean, abs=0.005)
    assert np.abs(data["body.omega_W"][late]).max() < 1.0, "the wheel rests once the turn is balanced"
