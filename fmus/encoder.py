"""Motor encoder: the NXT motor's tachometer, counting whole degrees.

The count is the shaft angle in encoder steps, rounded down:
``count = floor(phi * counts_per_revolution / (2 pi))``; ``angle`` is the same count in
radians, the angle a controller sees.
"""

import math

from pythonfmu import Fmi2Variability, Integer
from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import SingletrackSlave
from .robot import ENCODER_COUNTS


class Encoder(SingletrackSlave):
    """Incremental encoder with the NXT motor's 1 degree resolution."""

    description = "NXT motor tachometer: shaft angle to whole encoder counts (1 degree)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.integer_parameter("counts_per_revolution", ENCODER_COUNTS, "encoder counts per shaft revolution",
                               minimum=1)
        self.input("phi", 0.0, "rad", "shaft angle relative to the motor housing")
        self.output("count", None, "tacho count in encoder steps (NXT: degrees)", kind=Integer,
                    variability=Fmi2Variability.discrete, depends_on=("phi",), getter=self._count)
        self.output("angle", "rad", "shaft angle as measured: count times the resolution",
                    variability=Fmi2Variability.discrete, depends_on=("phi",),
                    getter=lambda: self._count() * 2.0 * math.pi / self.counts_per_revolution)

    def advance(self, time, step):
        """The encoder has no dynamics: its outputs follow the input."""

    def _count(self):
        return math.floor(self.phi * self.counts_per_revolution / (2.0 * math.pi) + 1e-9)
