"""State feedback for the gyroscopic model (thesis 4.2): the gimbal rate from the lean.

    omega_G_cmd = clip(-(K_omega_B omega_B + K_phi_B phi_B + K_phi_G phi_G), +-omega_G_max)

x = [omega_B, phi_B, phi_G] is the state of eq. 25, whose input is the gimbal rate.
"""

from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import SingletrackSlave


class GimbalFeedback(SingletrackSlave):
    """u = -K x for the control moment gyroscope, with a gimbal rate limit."""

    description = "State feedback for the gyroscopic model: gimbal rate from the lean states (thesis 4.2)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("K_omega_B", -10.0, "1", "gain on the lean rate, rad/s per rad/s")
        self.parameter("K_phi_B", -50.0, "1/s", "gain on the lean, rad/s per rad")
        self.parameter("K_phi_G", 3.0, "1/s", "gain on the gimbal angle, rad/s per rad")
        self.parameter("omega_G_max", 10.0, "rad/s", "gimbal rate limit", above=0.0)
        self.input("omega_B", 0.0, "rad/s", "lean rate")
        self.input("phi_B", 0.0, "rad", "lean")
        self.input("phi_G", 0.0, "rad", "gimbal angle")
        self.output("omega_G_cmd", "rad/s", "gimbal rate command", depends_on=("omega_B", "phi_B", "phi_G"),
                    getter=self._law)

    def advance(self, time, step):
        """The law has no state."""

    def _law(self):
        rate = -(self.K_omega_B * self.omega_B + self.K_phi_B * self.phi_B + self.K_phi_G * self.phi_G)
        return min(max(rate, -self.omega_G_max), self.omega_G_max)
