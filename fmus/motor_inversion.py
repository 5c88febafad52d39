"""The motor model a controller inverts to turn a wheel torque into a motor voltage:
the measured characteristic (eq. 43), U = c3 tau^3 + c1 tau, or the DC motor with back-EMF
compensation, U = R tau / k_t + k_e omega_rel (tau per motor, omega_rel the wheel's speed
relative to the body)."""

from .plumbing import Selector
from .robot import MOTOR

VOLTAGE_LAW = Selector("VoltageLaw", "how a controller turns its torque command into a motor voltage", (
    ("torque", "none: the torque command only"),
    ("measured", "the measured characteristic U = c3 tau^3 + c1 tau (eq. 43)"),
    ("back_emf", "the DC motor with back-EMF compensation, U = R tau / k_t + k_e omega_rel"),
    ("motor_in_design", "the motors are in the design: the gain gives their stall torque n k_t U / R"),
))
TORQUE, MEASURED, BACK_EMF, MOTOR_IN_DESIGN = range(len(VOLTAGE_LAW.items))


def declare_motor_inversion(slave):
    """The motor parameters (NXT motor, Table 5 and eq. 43) and the voltage limit."""
    slave.parameter("k_e", MOTOR["k_e"], "V.s/rad", "motor back-EMF constant", above=0.0)
    slave.parameter("k_t", MOTOR["k_t"], "N.m/A", "motor torque constant", above=0.0)
    slave.parameter("R", MOTOR["R"], "Ohm", "motor resistance", above=0.0)
    slave.parameter("c3", MOTOR["c3"], "V/(N.m)3", "eq. 43 cubic coefficient", minimum=0.0)
    slave.parameter("c1", MOTOR["c1"], "V/(N.m)", "eq. 43 linear coefficient", above=0.0)
    slave.parameter("U_max", MOTOR["U_max"], "V", "voltage limit", above=0.0)


def motor_voltage(slave, per_motor_torque, omega_rel, measured_curve):
    """The voltage (not yet limited) that gives ``per_motor_torque`` at ``omega_rel``."""
    if measured_curve:
        return slave.c3 * per_motor_torque ** 3 + slave.c1 * per_motor_torque
    return slave.R * per_motor_torque / slave.k_t + slave.k_e * omega_rel
