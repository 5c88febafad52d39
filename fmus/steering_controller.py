"""Steering for motion control (thesis guideline 4): follow a heading or a circle at the
speed given, while the balance loop holds the lean that balances the turn.

Heading (``mode`` 0): the steering makes the heading error decay at ``bandwidth`` whatever
the speed, theta' = (v/a) tan(alpha) = bandwidth * (heading_ref - theta), so

    alpha_cmd = atan(a * bandwidth * wrap(heading_ref - theta) / v)        (scheduled on 1/v)

Circle (``mode`` 1, centre and radius, ``turn`` +1 counter-clockwise, -1 clockwise): the
heading to follow is the circle's tangent bent towards the circle by the radial error,
atan(radial_gain * error / v), with the circle's own steering atan(a / radius) as feed-forward.

Lean: the turn is balanced at tan(phi) = v^2 tan(alpha) / (g a) (eq. 27 at rest in the
turn); ``phi_B_ref`` gives that lean to the balance loop, so the steering authority the
lean needs grows with v^2 and the balance loop is scheduled with it.
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import Selector, SingletrackSlave
from .robot import G, GEOMETRY

STEERING = Selector("Steering", "what the steering follows", (
    ("heading", "the heading heading_ref"),
    ("circle", "the circle of centre (center_x, center_y) and radius"),
))
HEADING, CIRCLE = range(len(STEERING.items))


class SteeringController(SingletrackSlave):
    """Heading or circle following by the front wheel, with the balancing lean."""

    description = "Steering for heading or circle following, and the lean that balances the turn"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.selector_parameter("mode", STEERING, HEADING, "what to follow")
        self.parameter("center_x", 0.0, "m", "circle centre, x (mode circle)")
        self.parameter("center_y", 2.0, "m", "circle centre, y (mode circle)")
        self.parameter("radius", 2.0, "m", "circle radius (mode circle)", above=0.0)
        self.integer_parameter("turn", 1, "+1: counter-clockwise, -1: clockwise (mode circle)", minimum=-1, maximum=1)
        self.parameter("bandwidth", 1.5, "1/s", "heading loop bandwidth", above=0.0)
        self.parameter("radial_gain", 1.0, "1/s", "radial error to heading correction (mode circle)", minimum=0.0)
        self.parameter("alpha_max", 0.5, "rad", "steering command limit", above=0.0)
        self.parameter("a", GEOMETRY["a"], "m", "wheelbase", above=0.0)
        self.parameter("g", G, "m/s2", "gravitational acceleration", above=0.0)
        self.parameter("v_min", 0.05, "m/s", "below this speed the wheel is not steered", above=0.0)
        self.input("x", 0.0, "m", "position, x")
        self.input("y", 0.0, "m", "position, y")
        self.input("theta", 0.0, "rad", "heading")
        self.input("v", 0.0, "m/s", "forward speed")
        self.input("alpha", 0.0, "rad", "present steering angle")
        self.input("heading_ref", 0.0, "rad", "heading to follow (mode heading): a reference, set by events or a signal")
        everything = ("x", "y", "theta", "v", "heading_ref")
        self.output("alpha_cmd", "rad", "steering angle command", depends_on=everything,
                    getter=lambda: self._steering()[0])
        self.output("heading_error", "rad", "heading to follow minus heading", depends_on=everything,
                    getter=lambda: self._steering()[1])
        self.output("radius_error", "m", "distance from the circle's centre minus its radius (mode circle)",
                    depends_on=("x", "y"), getter=self._radius_error)
        self.output("phi_B_ref", "rad", "lean that balances the present turn", depends_on=("v", "alpha"),
                    getter=lambda: math.atan(self.v * self.v * math.tan(self.alpha) / (self.g * self.a)))

    def advance(self, time, step):
        """The law has no state."""

    def _radius_error(self):
        if self.mode != CIRCLE:
            return 0.0
        return math.hypot(self.x - self.center_x, self.y - self.center_y) - self.radius

    def _steering(self):
        """(steering command, heading error)."""
        if self.mode == CIRCLE:
            bearing = math.atan2(self.y - self.center_y, self.x - self.center_x)
            tangent = bearing + self.turn * math.pi / 2
            correction = math.atan(self.radial_gain * self._radius_error() / max(self.v, self.v_min))
            target = tangent + self.turn * correction
            feedforward = self.turn * self.a / self.radius
        else:
            target, feedforward = self.heading_ref, 0.0
        error = math.remainder(target - self.theta, 2 * math.pi)
        if self.v < self.v_min:
            return 0.0, error
        command = math.atan(feedforward + self.a * self.bandwidth * error / self.v)
        return min(max(command, -self.alpha_max), self.alpha_max), error
