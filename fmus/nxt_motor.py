"""The calibrated NXT motor's static law, shared by the motor FMU and by the controllers
that invert it. Per motor, at a steady current i (``fmus/robot.py`` MOTOR):

    U - k_e omega = R i + c3 (k_t i)^3,    tau = k_t i,

so a torque tau at the relative wheel speed omega needs ``U = c3 tau^3 + (R / k_t) tau +
k_e omega``; at stall (omega = 0) this is the measured stall curve (eq. 43)."""

import math

from .plumbing import Selector
from .robot import MOTOR

VOLTAGE_LAW = Selector("VoltageLaw", "how a controller turns its torque command into a motor voltage", (
    ("torque", "none: the torque command only"),
    ("measured", "the stall curve alone, U = c3 tau^3 + (R / k_t) tau (eq. 43): the thesis's conversion"),
    ("back_emf", "the motor inverted: U = c3 tau^3 + (R / k_t) tau + k_e omega_rel"),
    ("motor_in_design", "the motors are in the design: the gain gives their stall torque"),
))
TORQUE, MEASURED, BACK_EMF, MOTOR_IN_DESIGN = range(len(VOLTAGE_LAW.items))


def declare_motor_inversion(slave):
    """The motor parameters a controller inverts (the calibrated NXT motor) and the voltage limit."""
    slave.parameter("k_e", MOTOR["k_e"], "V.s/rad", "motor back-EMF constant", above=0.0)
    slave.parameter("k_t", MOTOR["k_t"], "N.m/A", "motor torque constant", above=0.0)
    slave.parameter("R", MOTOR["R"], "Ohm", "motor resistance with driver and battery", above=0.0)
    slave.parameter("c3", MOTOR["c3"], "V/(N.m)3", "motor driver drop, cubic coefficient of the stall curve (eq. 43)",
                    minimum=0.0)
    slave.parameter("U_max", MOTOR["U_max"], "V", "voltage limit", above=0.0)


def motor_voltage(slave, per_motor_torque, omega_rel, back_emf):
    """The voltage (not yet limited) that gives ``per_motor_torque`` at ``omega_rel``, or at
    stall when ``back_emf`` is false."""
    voltage = slave.c3 * per_motor_torque ** 3 + slave.R / slave.k_t * per_motor_torque
    return voltage + slave.k_e * omega_rel if back_emf else voltage


def motor_torque(slave, voltage, omega_rel):
    """The torque of one motor at ``voltage`` and ``omega_rel``, once its current settled."""
    return slave.k_t * motor_current(voltage - slave.k_e * omega_rel, slave.R, slave.k_t, slave.c3)


def motor_current(voltage, R, k_t, c3):
    """The current i with ``R i + c3 (k_t i)^3 = voltage``: the stall curve (eq. 43) solved."""
    return math.copysign(stall_torque(abs(voltage), c3, R / k_t), voltage) / k_t


def stall_torque(voltage, c3, c1):
    """The torque >= 0 with ``c3 tau^3 + c1 tau = voltage`` (eq. 43): the one real root of the
    cubic, in its hyperbolic form (accurate at small voltages too)."""
    if c3 == 0.0:
        return voltage / c1
    scale = 2.0 * math.sqrt(c1 / (3.0 * c3))
    return scale * math.sinh(math.asinh(1.5 * voltage / c1 * math.sqrt(3.0 * c3 / c1)) / 3.0)
