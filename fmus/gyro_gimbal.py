"""Gyroscopic gimbal: the control moment gyroscope of thesis 2.3 and appendix A.

A spin wheel of inertia ``J_S`` turns at the constant speed ``omega_S`` inside a gimbal
whose axis is perpendicular to the lean axis. Turning the gimbal at ``omega_G`` gives
the body the lean torque (eq. 20, 21)

    tau_lean = -J_S omega_S omega_G cos(phi_G)

``mode = 0`` is the thesis's kinematic model: the gimbal rate is the input.
``mode = 1`` drives the gimbal by a motor torque ``tau_G``; the gimbal axis then also
feels the gyroscopic reaction of the body's lean rate (docs/thesis-errata.md, erratum 8):

    J_G omega_G' = tau_G + J_S omega_S omega_B cos(phi_G) - k_G omega_G

With this sign the coupling is lossless: the power it takes from the body,
``-tau_lean omega_B``, is the power it gives the gimbal. The spin wheel's data are
not in the thesis; the defaults are a 0.5 kg, 6 cm radius disc at about 7600 rpm
(angular momentum 0.72 N m s, enough to hold the robot's 0.39 N m of gravity torque at
10 degrees with a gimbal rate of about 0.5 rad/s).
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import Selector, SingletrackSlave, rk4
from .robot import GYROSCOPE

GIMBAL_INPUT = Selector("GimbalInput", "what drives the gimbal", (
    ("rate", "the gimbal rate omega_G_cmd (the thesis's)"),
    ("torque", "the gimbal motor's torque tau_G"),
))
KINEMATIC, TORQUE_DRIVEN = range(len(GIMBAL_INPUT.items))


class GyroGimbal(SingletrackSlave):
    """Spin wheel in a gimbal, driven by a rate (kinematic) or by a motor torque."""

    description = "Control moment gyroscope on a gimbal: lean torque on the body (thesis 2.3, app. A)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("J_S", GYROSCOPE["J_S"], "kg.m2", "moment of inertia of the spin wheel about its spin "
                       "axis (chosen: solid disc, 0.5 kg, 0.06 m radius)", above=0.0)
        self.parameter("omega_S", GYROSCOPE["omega_S"], "rad/s", "constant spin speed of the wheel (chosen)")
        self.parameter("J_G", 2e-3, "kg.m2", "moment of inertia of gimbal and wheel about the gimbal "
                       "axis (mode torque)", above=0.0)
        self.parameter("k_G", 1e-3, "N.m.s/rad", "viscous friction of the gimbal axis (mode torque)",
                       minimum=0.0)
        self.parameter("max_step", 1e-3, "s", "longest internal integration step (RK4, mode torque)",
                       above=0.0)
        self.selector_parameter("mode", GIMBAL_INPUT, KINEMATIC, "the gimbal's input")
        self.input("omega_G_cmd", 0.0, "rad/s", "commanded gimbal rate (mode rate)")
        self.input("tau_G", 0.0, "N.m", "gimbal motor torque (mode torque)")
        self.input("omega_B", 0.0, "rad/s", "lean rate of the body (mode torque: gyroscopic reaction)")
        self.output("phi_G", "rad", "gimbal angle", start=0.0)
        self.output("omega_G", "rad/s", "gimbal rate (mode rate: the command; mode torque: a state)",
                    start=0.0, getter=self._gimbal_rate, depends_on=("omega_G_cmd",))
        self.output("tau_lean", "N.m", "lean torque of the gyroscope on the body",
                    depends_on=("omega_G_cmd",), getter=self._lean_torque)

    def advance(self, time, step):
        if self.mode == KINEMATIC:
            self.phi_G += self.omega_G_cmd * step
            return
        self.phi_G, self.omega_G = rk4(self._derivative, (self.phi_G, self.omega_G), step, self.max_step)

    def _derivative(self, state):
        phi_G, omega_G = state
        momentum = self.J_S * self.omega_S
        torque = self.tau_G + momentum * self.omega_B * math.cos(phi_G) - self.k_G * omega_G
        return omega_G, torque / self.J_G

    def _gimbal_rate(self):
        return self.omega_G_cmd if self.mode == KINEMATIC else self.omega_G

    def _lean_torque(self):
        return -self.J_S * self.omega_S * self._gimbal_rate() * math.cos(self.phi_G)
