"""Planar kinematics of the single-track robot: thesis 2.4, eq. 35 with erratum 7 (docs/thesis-errata.md).

    x' = v cos(theta),  y' = v sin(theta),  theta' = (v / a) tan(alpha)

The wheelbase ``a`` divides, not the height ``l`` (docs/thesis-errata.md, erratum 7). The front
wheel is turned by a steering servo: it follows the command with the time constant
``T_steer``, at most at ``alpha_dot_max`` and within ``+-alpha_max``:

    alpha' = clip((clip(alpha_cmd, +-alpha_max) - alpha) / T_steer, +-alpha_dot_max)

The outputs ``v``, ``alpha`` and ``alpha_dot`` are the steering forcing the
reaction-wheel body needs. At a constant angle the robot drives a circle of radius
``a / tan(alpha)``.
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import SingletrackSlave
from .robot import GEOMETRY


class PlanarKinematics(SingletrackSlave):
    """Position and heading in the plane from speed and a rate-limited steering servo."""

    description = "Planar kinematics of the single-track robot with a steering servo (thesis eq. 35)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("a", GEOMETRY["a"], "m", "wheelbase (not given in the thesis; chosen for the NXT robot)",
                       above=0.0)
        self.parameter("T_steer", 0.05, "s", "time constant of the steering servo", above=0.0)
        self.parameter("alpha_dot_max", 3.0, "rad/s", "rate limit of the steering servo", above=0.0)
        self.parameter("alpha_max", 0.6, "rad", "steering lock", above=0.0, maximum=1.5)
        self.parameter("max_step", 1e-3, "s", "longest internal integration step (RK4)", above=0.0)
        self.input("v_cmd", 0.0, "m/s", "forward speed of the rear wheel")
        self.input("alpha_cmd", 0.0, "rad", "commanded steering angle of the front wheel")
        self.output("x", "m", "position, x coordinate", start=0.0)
        self.output("y", "m", "position, y coordinate", start=0.0)
        self.output("theta", "rad", "heading, counter-clockwise from the x axis", start=0.0)
        self.output("alpha", "rad", "steering angle of the front wheel", start=0.0)
        self.output("alpha_dot", "rad/s", "steering rate of the front wheel",
                    depends_on=("alpha_cmd",), getter=lambda: self._steering_rate(self.alpha))
        self.output("v", "m/s", "forward speed", depends_on=("v_cmd",), getter=lambda: self.v_cmd)
        self.output("yaw_rate", "rad/s", "heading rate (v / a) tan(alpha)", depends_on=("v_cmd",),
                    getter=lambda: self.v_cmd / self.a * math.tan(self.alpha))

    def advance(self, time, step):
        count = max(1, math.ceil(step / self.max_step - 1e-9))
        for _ in range(count):
            self._rk4(step / count)

    def _rk4(self, h):
        """One classical Runge-Kutta step of eq. 35 and the servo, written out on plain floats
        (a generic RK4 over tuples costs nearly twice as much)."""
        v, turn, servo, cos, sin, tan = self.v_cmd, self.v_cmd / self.a, self._steering_rate, math.cos, math.sin, math.tan
        theta, alpha, half = self.theta, self.alpha, 0.5 * h
        # each stage: heading and steering rates at (theta, alpha) of the stage
        t1, a1 = turn * tan(alpha), servo(alpha)
        theta2, alpha2 = theta + half * t1, alpha + half * a1
        t2, a2 = turn * tan(alpha2), servo(alpha2)
        theta3, alpha3 = theta + half * t2, alpha + half * a2
        t3, a3 = turn * tan(alpha3), servo(alpha3)
        theta4, alpha4 = theta + h * t3, alpha + h * a3
        t4, a4 = turn * tan(alpha4), servo(alpha4)
        sixth = h / 6.0
        self.x += sixth * (v * cos(theta) + 2.0 * (v * cos(theta2)) + 2.0 * (v * cos(theta3)) + v * cos(theta4))
        self.y += sixth * (v * sin(theta) + 2.0 * (v * sin(theta2)) + 2.0 * (v * sin(theta3)) + v * sin(theta4))
        self.theta = theta + sixth * (t1 + 2.0 * t2 + 2.0 * t3 + t4)
        self.alpha = alpha + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4)

    def _steering_rate(self, alpha):
        target = min(max(self.alpha_cmd, -self.alpha_max), self.alpha_max)
        rate = (target - alpha) / self.T_steer
        return min(max(rate, -self.alpha_dot_max), self.alpha_dot_max)
