"""DC motor: the LEGO NXT motor of thesis 2.1 and 3.2, as a torque source.

The motor has no mechanical state of its own: its rotor inertia and friction are
lumped into the load it drives (the reaction wheel, J_W and k_W in Table 4). Per
motor, with the voltage saturated to ``U_s = clip(U, -U_max, U_max)`` and the
motor speed ``w_m = gear_ratio * omega``:

- ``torque_law`` ``dc``, DC motor without inductance (eq. 1 with di/dt = 0):
  ``i = (U_s - k_e w_m) / R``, ``tau_m = k_t i - b w_m``;
- ``dc_inductance``, DC motor with inductance (eq. 1): ``L di/dt = U_s - k_e w_m - R i``,
  integrated exactly for inputs held over the step, so it is stable at any step
  (L/R is about 0.9 ms);
- ``measured``, the measured stall characteristic (eq. 43):
  ``U = c3 tau_m^3 + c1 tau_m`` solved for ``tau_m``; ``i = tau_m / k_t``.

With ``speed_limit`` the measured no-load speed (eq. 42, ``w_nl = s1 |U_s| - s0``) bounds
the motor: at or beyond it the motor gives no torque in the direction of motion. With
``current_limit`` the current is clamped to ``I_max``. The output torque on the driven
shaft is ``n_motors * gear_ratio * tau_m``.
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import Selector, SingletrackSlave
from .robot import MOTOR

TORQUE_LAW = Selector("TorqueLaw", "how a motor's torque follows from its voltage", (
    ("dc", "DC motor without inductance (eq. 1, di/dt = 0)"),
    ("dc_inductance", "DC motor with inductance (eq. 1)"),
    ("measured", "the measured stall characteristic (eq. 43)"),
))
DC_NO_INDUCTANCE, DC_WITH_INDUCTANCE, MEASURED_CHARACTERISTIC = range(len(TORQUE_LAW.items))


class DCMotor(SingletrackSlave):
    """LEGO NXT DC motor (thesis 2.1, 3.2; defaults from Table 5, eq. 42 and eq. 43)."""

    description = "LEGO NXT DC motor driving a shaft: voltage in, torque out (thesis 2.1, 3.2)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.1, step_size=0.001)
    internal_state = ("_current",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("k_e", MOTOR["k_e"], "V.s/rad", "back-EMF constant (Table 5)", above=0.0)
        self.parameter("k_t", MOTOR["k_t"], "N.m/A", "torque constant, equal to k_e in SI units (Table 5)",
                       above=0.0)
        self.parameter("R", MOTOR["R"], "Ohm", "winding resistance (Table 5)", above=0.0)
        self.parameter("L", MOTOR["L"], "H", "winding inductance (Table 5)", above=0.0)
        self.parameter("b", 0.0, "N.m.s/rad", "viscous friction at the motor shaft (the robot's is "
                       "lumped into k_W of the body)", minimum=0.0)
        self.parameter("U_max", MOTOR["U_max"], "V", "supply voltage limit: the input saturates at +-U_max "
                       "(Table 5)", above=0.0)
        self.parameter("I_max", MOTOR["I_max"], "A", "current limit, used when current_limit is on (Table 5)",
                       above=0.0)
        self.parameter("c3", MOTOR["c3"], "V/(N.m)3", "cubic coefficient of the measured torque "
                       "characteristic U = c3 tau^3 + c1 tau (eq. 43)", minimum=0.0)
        self.parameter("c1", MOTOR["c1"], "V/(N.m)", "linear coefficient of the measured torque "
                       "characteristic (eq. 43)", above=0.0)
        self.parameter("s1", MOTOR["s1"], "rad/(s.V)", "slope of the no-load speed w = s1 U - s0 (eq. 42)",
                       above=0.0)
        self.parameter("s0", MOTOR["s0"], "rad/s", "offset of the no-load speed (eq. 42)", minimum=0.0)
        self.parameter("gear_ratio", 1.0, "1", "motor speed per driven-shaft speed", above=0.0)
        self.integer_parameter("n_motors", 1, "number of identical motors driving the shaft together "
                               "(the robot's reaction wheel has 2)", minimum=1)
        self.selector_parameter("torque_law", TORQUE_LAW, DC_NO_INDUCTANCE, "how the torque follows from "
                                "the voltage")
        self.boolean_parameter("speed_limit", False, "limit the speed to the measured no-load "
                               "speed (eq. 42)")
        self.boolean_parameter("current_limit", False, "clamp the current to +-I_max")
        self.input("U", 0.0, "V", "commanded motor voltage")
        self.input("omega", 0.0, "rad/s", "speed of the driven shaft relative to the motor housing")
        self.output("tau", "N.m", "torque on the driven shaft from all motors",
                    depends_on=("U", "omega"), getter=lambda: self._torque()[0])
        self.output("i", "A", "current of one motor", depends_on=("U", "omega"),
                    getter=lambda: self._torque()[1])
        self.output("U_applied", "V", "voltage at the motor terminals after saturation",
                    depends_on=("U",), getter=self._applied_voltage)
        self._current = 0.0  # winding current with inductance (torque_law dc_inductance); zero: switched off
        self._torque_now = None  # (torque, current) for the present inputs, see changed()

    def advance(self, time, step):
        if self.torque_law != DC_WITH_INDUCTANCE:
            return
        steady = (self._applied_voltage() - self.k_e * self._motor_speed()) / self.R
        decay = math.exp(-step * self.R / self.L)
        self._current = self._clamp_current(steady + (self._current - steady) * decay)

    def _applied_voltage(self):
        return min(max(self.U, -self.U_max), self.U_max)

    def _motor_speed(self):
        return self.gear_ratio * self.omega

    def _quasi_static_current(self):
        steady = (self._applied_voltage() - self.k_e * self._motor_speed()) / self.R
        return self._clamp_current(steady)

    def _clamp_current(self, current):
        if self.current_limit:
            return min(max(current, -self.I_max), self.I_max)
        return current

    def changed(self):
        self._torque_now = None

    def _torque(self):
        """(torque on the driven shaft, current of one motor) for the present inputs, computed
        once until they change (``tau`` and ``i`` are read together)."""
        if self._torque_now is None:
            self._torque_now = self._compute_torque()
        return self._torque_now

    def _compute_torque(self):
        speed = self._motor_speed()
        if self.torque_law == MEASURED_CHARACTERISTIC:
            voltage = self._applied_voltage()
            motor_torque = math.copysign(stall_torque(abs(voltage), self.c3, self.c1), voltage)
            current = motor_torque / self.k_t
        else:
            current = self._current if self.torque_law == DC_WITH_INDUCTANCE else self._quasi_static_current()
            motor_torque = self.k_t * current - self.b * speed
        if self.speed_limit and motor_torque * speed > 0.0:
            no_load_speed = max(0.0, self.s1 * abs(self._applied_voltage()) - self.s0)
            if abs(speed) >= no_load_speed:
                motor_torque, current = 0.0, 0.0
        return self.n_motors * self.gear_ratio * motor_torque, current


def stall_torque(voltage, c3, c1):
    """Torque >= 0 with ``c3 tau^3 + c1 tau = voltage`` (eq. 43), by Cardano's formula."""
    if c3 == 0.0:
        return voltage / c1
    p, q = c1 / c3, -voltage / c3
    u = (-q / 2.0 + math.sqrt(q * q / 4.0 + p ** 3 / 27.0)) ** (1.0 / 3.0)
    return u - p / (3.0 * u)
