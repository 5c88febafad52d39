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

from .plumbing import SingletrackSlave, rk4


class PlanarKinematics(SingletrackSlave):
    """Position and heading in the plane from speed and a rate-limited steering servo."""

    description = "Planar kinematics of the single-track robot with a steering servo (thesis eq. 35)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("a", 0.25, "m", "wheelbase (not given in the thesis; chosen for the NXT robot)",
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
        state = (self.x, self.y, self.theta, self.alpha)
        self.x, self.y, self.theta, self.alpha = rk4(self._derivative, state, step, self.max_step)

    def _derivative(self, state):
        _, _, theta, alpha = state
        v = self.v_cmd
        return (v * math.cos(theta), v * math.sin(theta), v / self.a * math.tan(alpha),
                self._steering_rate(alpha))

    def _steering_rate(self, alpha):
        target = min(max(self.alpha_cmd, -self.alpha_max), self.alpha_max)
        rate = (target - alpha) / self.T_steer
        return min(max(rate, -self.alpha_dot_max), self.alpha_dot_max)
