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
``-tau_lean omega_B``, is the power it gives the gimbal. Exchanged explicitly (Jacobi: each
side steps on the other's value at the step's start) this lossless oscillation gains energy
every step (x1e5 in 2 s at 1 ms), so mode torque requires Gauss-Seidel (one side steps on the
other's new value; in either order the energy stays within 5 % at 1 ms), which the
modelDescription declares for the master. The spin wheel's data are
not in the thesis; the defaults are a 0.5 kg, 6 cm radius disc at about 7600 rpm
(angular momentum 0.72 N m s, enough to hold the robot's 0.39 N m of gravity torque at
10 degrees with a gimbal rate of about 0.5 rad/s).
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import AlgorithmRequirement, Selector, SingletrackSlave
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
    algorithm_requirements = (AlgorithmRequirement(
        "mode", TORQUE_DRIVEN, "gauss-seidel",
        "its gyroscopic coupling with the body is lossless, and exchanged explicitly (Jacobi) it gains "
        "energy every step"),)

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
        count = max(1, math.ceil(step / self.max_step - 1e-9))
        for _ in range(count):
            self._rk4(step / count)

    def _rk4(self, h):
        """One classical Runge-Kutta step of the gimbal's equation of motion, written out on
        plain floats."""
        phi, rate, half, cos = self.phi_G, self.omega_G, 0.5 * h, math.cos
        drive, gyroscopic, k_G, J_G = self.tau_G, self.J_S * self.omega_S * self.omega_B, self.k_G, self.J_G
        # each stage: the gimbal's acceleration at (phi, rate) of the stage
        a1 = (drive + gyroscopic * cos(phi) - k_G * rate) / J_G
        phi2, rate2 = phi + half * rate, rate + half * a1
        a2 = (drive + gyroscopic * cos(phi2) - k_G * rate2) / J_G
        phi3, rate3 = phi + half * rate2, rate + half * a2
        a3 = (drive + gyroscopic * cos(phi3) - k_G * rate3) / J_G
        phi4, rate4 = phi + h * rate3, rate + h * a3
        a4 = (drive + gyroscopic * cos(phi4) - k_G * rate4) / J_G
        sixth = h / 6.0
        self.phi_G = phi + sixth * (rate + 2.0 * rate2 + 2.0 * rate3 + rate4)
        self.omega_G = rate + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4)

    def _gimbal_rate(self):
        return self.omega_G_cmd if self.mode == KINEMATIC else self.omega_G

    def _lean_torque(self):
        return -self.J_S * self.omega_S * self._gimbal_rate() * math.cos(self.phi_G)
