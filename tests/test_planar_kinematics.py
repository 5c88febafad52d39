"""The kinematics FMU: eq. 35 with erratum 7 (theta' = v tan(alpha) / a) and the steering servo."""

import math

import numpy as np
import pytest

from helpers import run

A = 0.25


@pytest.mark.parametrize("alpha", [0.1, -0.3])
def test_constant_steering_drives_a_circle_of_radius_a_over_tan_alpha(load, alpha):
    kinematics = load("PlanarKinematics", alpha=alpha)
    times, rows = run(kinematics, 1e-3, 3000, ["x", "y", "theta"], {"v_cmd": 1.0, "alpha_cmd": alpha})
    x, y, theta = np.array(rows).T
    radius = A / math.tan(alpha)
    distance = np.hypot(x, y - radius)  # the centre of the turn is at (0, radius)
    assert np.abs(distance - abs(radius)).max() < 1e-9
    np.testing.assert_allclose(theta, np.array(times) * math.tan(alpha) / A, atol=1e-9)
    assert kinematics.get("yaw_rate") == pytest.approx(math.tan(alpha) / A, rel=1e-12)


def test_steering_servo_is_rate_limited_and_stops_at_the_lock(load):
    kinematics = load("PlanarKinematics")
    times, rows = run(kinematics, 1e-3, 1000, ["alpha", "alpha_dot"], {"v_cmd": 1.0, "alpha_cmd": 1.0})
    alpha, alpha_dot = np.array(rows).T
    assert alpha_dot.max() == pytest.approx(3.0)
    assert np.all(np.diff(alpha) <= 3.0 * 1e-3 + 1e-12)
    assert alpha[-1] == pytest.approx(0.6, abs=1e-6), "the servo stops at the steering lock"
    assert kinematics.get("v") == 1.0
