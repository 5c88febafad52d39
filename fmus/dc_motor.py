"""DC motor: the LEGO NXT motor of thesis 2.1 and 3.2, calibrated to its measurements, as a
torque source.

The motor has no mechanical state of its own: its rotor inertia and friction are
lumped into the load it drives (the reaction wheel, J_W and k_W in Table 4). Per
motor, with the voltage saturated to ``U_s = clip(U, -U_max, U_max)`` and the
motor speed ``w_m = gear_ratio * omega``, the winding current follows

    L di/dt = U_s - k_e w_m - R i - c3 (k_t i)^3,     tau_m = k_t i - b w_m,

where ``c3 (k_t i)^3`` is the voltage the brick's driver and battery lose at high current:
at stall it makes ``U = c3 tau^3 + (R / k_t) tau``, the measured stall curve (eq. 43); with
no load the speed is ``U / k_e``, the measured no-load speed (eq. 42) at U_max
(``fmus/robot.py`` says how the defaults follow from both).

- ``torque_law`` ``dc``: without inductance (di/dt = 0), the current solved from the cubic;
- ``dc_inductance``: with inductance, L/R about 0.4 ms, each step integrated towards the
  held inputs' steady current with the chord resistance between the present and the steady
  current (exact when c3 = 0, and stable at any step).

The output torque on the driven shaft is ``n_motors * gear_ratio * tau_m``.
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from .nxt_motor import motor_current
from .plumbing import Selector, SingletrackSlave
from .robot import MOTOR

TORQUE_LAW = Selector("TorqueLaw", "how a motor's torque follows from its voltage", (
    ("dc", "DC motor without inductance (eq. 1, di/dt = 0)"),
    ("dc_inductance", "DC motor with inductance (eq. 1)"),
))
DC_NO_INDUCTANCE, DC_WITH_INDUCTANCE = range(len(TORQUE_LAW.items))


class DCMotor(SingletrackSlave):
    """LEGO NXT DC motor (thesis 2.1, 3.2; calibrated to eq. 42 and eq. 43)."""

    description = "LEGO NXT DC motor driving a shaft: voltage in, torque out (thesis 2.1, 3.2)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.1, step_size=0.001)
    internal_state = ("_current",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("k_e", MOTOR["k_e"], "V.s/rad", "back-EMF constant: U_max over the no-load speed at U_max "
                       "(eq. 42)", above=0.0)
        self.parameter("k_t", MOTOR["k_t"], "N.m/A", "torque constant, equal to k_e in SI units", above=0.0)
        self.parameter("R", MOTOR["R"], "Ohm", "resistance of winding, driver and battery: the slope c1 k_t of "
                       "the stall curve at zero torque (eq. 43)", above=0.0)
        self.parameter("c3", MOTOR["c3"], "V/(N.m)3", "driver and battery drop c3 (k_t i)^3 at high current: "
                       "the cubic coefficient of the stall curve (eq. 43)", minimum=0.0)
        self.parameter("L", MOTOR["L"], "H", "winding inductance (Table 5)", above=0.0)
        self.parameter("b", 0.0, "N.m.s/rad", "viscous friction at the motor shaft (the robot's is "
                       "lumped into k_W of the body)", minimum=0.0)
        self.parameter("U_max", MOTOR["U_max"], "V", "supply voltage limit: the input saturates at +-U_max "
                       "(Table 5)", above=0.0)
        self.parameter("gear_ratio", 1.0, "1", "motor speed per driven-shaft speed", above=0.0)
        self.integer_parameter("n_motors", 1, "number of identical motors driving the shaft together "
                               "(the robot's reaction wheel has 2)", minimum=1)
        self.selector_parameter("torque_law", TORQUE_LAW, DC_NO_INDUCTANCE, "how the torque follows from "
                                "the voltage")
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
        steady = self._steady_current()
        present = self._current
        chord_resistance = self.R + self.c3 * self.k_t ** 3 * (steady ** 2 + steady * present + present ** 2)
        self._current = steady + (present - steady) * math.exp(-step * chord_resistance / self.L)

    def _applied_voltage(self):
        return min(max(self.U, -self.U_max), self.U_max)

    def _motor_speed(self):
        return self.gear_ratio * self.omega

    def _steady_current(self):
        """The current at which the held voltage, less the back-EMF, is all lost in R and the drop."""
        return motor_current(self._applied_voltage() - self.k_e * self._motor_speed(), self.R, self.k_t, self.c3)

    def changed(self):
        self._torque_now = None

    def _torque(self):
        """(torque on the driven shaft, current of one motor) for the present inputs, computed
        once until they change (``tau`` and ``i`` are read together)."""
        if self._torque_now is None:
            current = self._current if self.torque_law == DC_WITH_INDUCTANCE else self._steady_current()
            motor_torque = self.k_t * current - self.b * self._motor_speed()
            self._torque_now = self.n_motors * self.gear_ratio * motor_torque, current
        return self._torque_now
