"""State feedback on the true states: u = -K x, limited, as the thesis's simulations used it.

    tau = clip(-(K_omega_B omega_B + K_phi_B (phi_B - phi_B_ref) + K_omega_W omega_W
                 + K_alpha alpha), +-tau_max)

x is the state of the reaction-wheel model (eq. 19) or, with the steering angle, of the
planar model (eq. 34). ``phi_B_ref`` is a lean to hold, e.g. the lean that balances a
turn, from the SteeringController.

With ``sample_period`` 0 the law is continuous (a direct feedthrough, evaluated at every
communication point); otherwise it samples its inputs every ``sample_period`` and holds
the torque. For a motor, ``voltage_law`` turns the torque into a voltage as the
BalanceController does (``fmus/nxt_motor.py``: torque, none, the torque drives the wheel
directly; measured, the stall curve of eq. 43; back_emf, the motor inverted), within +-U_max.
"""

from pythonfmu.default_experiment import DefaultExperiment

from .nxt_motor import BACK_EMF, MEASURED, TORQUE, VOLTAGE_LAW, declare_motor_inversion, motor_voltage
from .plumbing import SingletrackSlave
from .robot import STALL_TORQUE


class StateFeedback(SingletrackSlave):
    """u = -K x with saturation, continuous or sampled."""

    description = "State feedback u = -K x on the true lean states, with torque limit (thesis 4.1)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.001)
    internal_state = ("_held", "_samples", "_time")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("K_omega_B", -0.30842, "N.m.s/rad", "gain on the lean rate (default: the thesis's, eq. 52)")
        self.parameter("K_phi_B", -4.32037, "N.m/rad", "gain on the lean")
        self.parameter("K_omega_W", -4.2e-5, "N.m.s/rad", "gain on the wheel speed")
        self.parameter("K_alpha", 0.0, "N.m/rad", "gain on the steering angle (planar model)")
        self.parameter("tau_max", STALL_TORQUE, "N.m", f"torque limit (thesis 4.4: +-{STALL_TORQUE} N m)", above=0.0)
        self.parameter("sample_period", 0.0, "s", "0: continuous; else the sampling period", minimum=0.0)
        self.selector_parameter("voltage_law", VOLTAGE_LAW, TORQUE, "how the torque becomes a motor voltage",
                                offered=(TORQUE, MEASURED, BACK_EMF))
        self.integer_parameter("n_motors", 1, "motors sharing the torque", minimum=1)
        declare_motor_inversion(self)
        self.input("omega_B", 0.0, "rad/s", "lean rate")
        self.input("phi_B", 0.0, "rad", "lean")
        self.input("omega_W", 0.0, "rad/s", "wheel speed (ground frame)")
        self.input("alpha", 0.0, "rad", "steering angle (planar model)")
        self.input("phi_B_ref", 0.0, "rad", "lean to hold (0: upright)")
        feedthrough = ("omega_B", "phi_B", "omega_W", "alpha", "phi_B_ref")
        self.output("tau", "N.m", "wheel torque command", depends_on=feedthrough,
                    getter=lambda: self._law()[0])
        self.output("U", "V", "motor voltage for the torque (voltage_law measured or back_emf)", depends_on=feedthrough,
                    getter=lambda: self._law()[1])
        self._held = None  # the sampled (tau, U) of sampled mode
        self._samples, self._time = 0, 0.0

    def advance(self, time, step):
        self._law()
        self._time += step

    def _law(self):
        if self.sample_period <= 0.0:
            return self._compute()
        if self._held is None or self._samples * self.sample_period <= self._time + 1e-9 * self.sample_period:
            self._held = self._compute()
            self._samples += 1
        return self._held

    def _compute(self):
        torque = -(self.K_omega_B * self.omega_B + self.K_phi_B * (self.phi_B - self.phi_B_ref)
                   + self.K_omega_W * self.omega_W + self.K_alpha * self.alpha)
        torque = min(max(torque, -self.tau_max), self.tau_max)
        voltage = 0.0 if self.voltage_law == TORQUE else motor_voltage(
            self, torque / self.n_motors, self.omega_W - self.omega_B, self.voltage_law == BACK_EMF)
        return torque, min(max(voltage, -self.U_max), self.U_max)
