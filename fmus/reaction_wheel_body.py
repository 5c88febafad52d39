"""Reaction-wheel body: the lean dynamics of thesis 2.2 (eq. 9), nonlinear.

States: body lean ``phi_B`` and rate ``omega_B``, reaction-wheel angle ``phi_W`` and
speed ``omega_W``, both wheel quantities absolute (in the ground frame), as eq. 9's
friction term ``k_W (omega_W - omega_B)`` implies. With ``M = m_B l_1 + m_W (l_1 + l_2)``:

    J_B omega_B' = M g sin(phi_B) - tau - tau_steer + k_W omega_W - (k_W + k_B) omega_B + tau_ext
    J_W omega_W' = tau - k_W (omega_W - omega_B)

``tau`` is the motor torque on the wheel (the body feels ``-tau``), ``tau_ext`` any other
lean torque (a push, a gyroscope). The steering forcing of the planar model is taken
once, from eq. 27 multiplied by the mass moment (docs/thesis-errata.md, erratum 6; the thesis's
eq. 29 counts it twice):

    tau_steer = M ((v^2 / a) alpha cos(phi_B) + (b v / a) alpha')

When ``|phi_B|`` reaches ``phi_ground`` the body lies on the ground and the wheel is
blocked (Fig. 19; switch off with ``ground_contact`` for the robot hanging upside down): both rates are zero until the lean torques lift the body again.
The contact instant is located inside the integration step, so the ground does not
cost accuracy. Positive ``phi_B`` is a lean to the left, the side a positive
steering angle turns to.
"""

import math

from pythonfmu import Boolean, Fmi2Variability
from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import SingletrackSlave
from .robot import BODY, G, GEOMETRY


class ReactionWheelBody(SingletrackSlave):
    """Body and reaction wheel (thesis eq. 9; defaults from Table 4)."""

    description = "Lean dynamics of the single-track robot with its reaction wheel (thesis eq. 9)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.001)
    internal_state = ("_lying",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("J_B", BODY["J_B"], "kg.m2", "moment of inertia of the body about the ground "
                       "contact line, wheel mass included (Table 4, eq. 4)", above=0.0)
        self.parameter("J_W", BODY["J_W"], "kg.m2", "moment of inertia of the reaction wheel and motor "
                       "rotors about the wheel axis (Table 4; see docs/thesis-errata.md, erratum 5)", above=0.0)
        self.parameter("m_B", BODY["m_B"], "kg", "mass of the body (Table 4)", above=0.0)
        self.parameter("m_W", BODY["m_W"], "kg", "mass of the reaction wheel (Table 4)", minimum=0.0)
        self.parameter("l_1", BODY["l_1"], "m", "height of the body's centre of mass above the ground "
                       "contact line (Table 4: l, with the wheel at the centre of mass)", above=0.0)
        self.parameter("l_2", BODY["l_2"], "m", "height of the wheel axis above the body's centre of mass "
                       "(negative: below)")
        self.parameter("k_B", BODY["k_B"], "N.m.s/rad", "viscous friction of the body at the ground "
                       "(Table 4; docs/thesis-errata.md, erratum 4)", minimum=0.0)
        self.parameter("k_W", BODY["k_W"], "N.m.s/rad", "viscous friction of the wheel bearing "
                       "(Table 4; docs/thesis-errata.md, erratum 4)", minimum=0.0)
        self.parameter("g", G, "m/s2", "gravitational acceleration (Table 4)", minimum=0.0)
        self.parameter("a", GEOMETRY["a"], "m", "wheelbase (not given in the thesis; chosen for the NXT "
                       "robot)", above=0.0)
        self.parameter("b", GEOMETRY["b"], "m", "horizontal distance from the rear wheel contact to the centre "
                       "of mass (not given in the thesis; chosen)", minimum=0.0)
        self.parameter("phi_ground", math.pi / 2, "rad", "lean at which the body lies on the ground",
                       above=0.0, maximum=math.pi)
        self.boolean_parameter("ground_contact", True, "the body lies down at phi_ground (off: "
                               "the robot hangs free, e.g. upside down for identification)")
        self.parameter("max_step", 1e-3, "s", "longest internal integration step (RK4)", above=0.0)
        self.input("tau", 0.0, "N.m", "motor torque on the reaction wheel (the body feels -tau)")
        self.input("tau_ext", 0.0, "N.m", "external lean torque on the body (push, gyroscope)")
        self.input("v", 0.0, "m/s", "forward speed")
        self.input("alpha", 0.0, "rad", "front wheel steering angle")
        self.input("alpha_dot", 0.0, "rad/s", "front wheel steering rate")
        self.boolean_input("held", False, "true while a stand holds the body still (calibration, "
                           "identification); the wheel still turns")
        self.output("phi_B", "rad", "lean angle of the body from upright", start=0.0)
        self.output("omega_B", "rad/s", "lean rate of the body", start=0.0)
        self.output("omega_W", "rad/s", "speed of the reaction wheel (ground frame)", start=0.0)
        self.output("phi_W", "rad", "angle of the reaction wheel (ground frame)", start=0.0)
        self.output("omega_rel", "rad/s", "speed of the wheel relative to the body (the motor's "
                    "shaft speed)", getter=lambda: self.omega_W - self.omega_B)
        self.output("phi_rel", "rad", "angle of the wheel relative to the body (the motor "
                    "encoder's angle)", getter=lambda: self.phi_W - self.phi_B)
        self.output("on_ground", None, "true while the body lies on the ground", kind=Boolean,
                    variability=Fmi2Variability.discrete, getter=lambda: self._lying)
        self._lying = False

    def initialize(self):
        if self.ground_contact and abs(self.phi_B) >= self.phi_ground:
            self._lie_down(self.phi_B)

    def advance(self, time, step):
        self._forcing = self._lean_forcing()
        if step <= self.max_step:  # the usual case: one substep
            self._substep(step)
            return
        count = math.ceil(step / self.max_step - 1e-9)
        for _ in range(count):
            self._substep(step / count)

    def _substep(self, h):
        if self._lying and not self._lifts_off():
            return
        self._lying = False
        if self.held:
            self.omega_B = 0.0
        start = (self.phi_B, self.omega_B, self.omega_W, self.phi_W)
        end = self._rk4(start, h)
        if self.ground_contact and abs(end[0]) >= self.phi_ground:
            fraction = self._contact_fraction(start, h)
            self.phi_W = self._rk4(start, fraction * h)[3]
            self._lie_down(end[0])
        else:
            self.phi_B, self.omega_B, self.omega_W, self.phi_W = end

    def _rk4(self, state, h):
        """One classical Runge-Kutta step of eq. 9 from ``state`` = (phi_B, omega_B, omega_W,
        phi_W), written out on plain floats: it runs in every step, and a generic RK4 over
        tuples costs more than twice as much. Held, the body's rates are zero."""
        phi, rate, wheel, angle = state
        weight, turn, offset = self._forcing  # the lean torque's terms (see _lean_forcing)
        tau, k_W, friction, J_B, J_W = self.tau, self.k_W, self.k_W + self.k_B, self.J_B, self.J_W
        rest = offset - tau
        free, sin, cos, half = (0.0 if self.held else 1.0), math.sin, math.cos, 0.5 * h
        # each stage: the body's rate, its acceleration and the wheel's, at (phi, rate, wheel) of the stage
        p1, w1 = free * rate, (tau - k_W * (wheel - rate)) / J_W
        r1 = free * (weight * sin(phi) - turn * cos(phi) + rest + k_W * wheel - friction * rate) / J_B
        phi2, rate2, wheel2 = phi + half * p1, rate + half * r1, wheel + half * w1
        p2, w2 = free * rate2, (tau - k_W * (wheel2 - rate2)) / J_W
        r2 = free * (weight * sin(phi2) - turn * cos(phi2) + rest + k_W * wheel2 - friction * rate2) / J_B
        phi3, rate3, wheel3 = phi + half * p2, rate + half * r2, wheel + half * w2
        p3, w3 = free * rate3, (tau - k_W * (wheel3 - rate3)) / J_W
        r3 = free * (weight * sin(phi3) - turn * cos(phi3) + rest + k_W * wheel3 - friction * rate3) / J_B
        phi4, rate4, wheel4 = phi + h * p3, rate + h * r3, wheel + h * w3
        p4, w4 = free * rate4, (tau - k_W * (wheel4 - rate4)) / J_W
        r4 = free * (weight * sin(phi4) - turn * cos(phi4) + rest + k_W * wheel4 - friction * rate4) / J_B
        sixth = h / 6.0
        return (phi + sixth * (p1 + 2.0 * p2 + 2.0 * p3 + p4), rate + sixth * (r1 + 2.0 * r2 + 2.0 * r3 + r4),
                wheel + sixth * (w1 + 2.0 * w2 + 2.0 * w3 + w4),
                angle + sixth * (wheel + 2.0 * wheel2 + 2.0 * wheel3 + wheel4))

    def _lean_forcing(self):
        """The lean torque's terms, computed once a step (inputs and parameters hold over it):
        with the mass moment M = m_B l_1 + m_W l, the torque at lean phi_B is
        ``weight sin(phi_B) - turn cos(phi_B) + offset`` (gravity, the turn's forcing, and the
        steering rate's forcing with the external torque)."""
        mass_moment = self.m_B * self.l_1 + self.m_W * (self.l_1 + self.l_2)
        return (mass_moment * self.g, mass_moment * (self.v * self.v / self.a * self.alpha),
                self.tau_ext - mass_moment * (self.b * self.v / self.a * self.alpha_dot))

    def _lean_torque(self, phi_B):
        """Gravity, steering forcing and external torque on the body at lean ``phi_B``."""
        weight, turn, offset = self._forcing
        return weight * math.sin(phi_B) - turn * math.cos(phi_B) + offset

    def _contact_fraction(self, start, h):
        """Fraction of the step ``h`` after which ``|phi_B|`` reaches the ground (Illinois method)."""
        def excess(fraction):
            return abs(self._rk4(start, fraction * h)[0]) - self.phi_ground

        low, high = 0.0, 1.0
        f_low, f_high = excess(low), excess(high)
        for _ in range(60):
            fraction = high - f_high * (high - low) / (f_high - f_low)
            f_mid = excess(fraction)
            if abs(f_mid) < 1e-14 or high - low < 1e-12:
                break
            if (f_mid > 0) == (f_high > 0):
                high, f_high = fraction, f_mid
                f_low *= 0.5
            else:
                low, f_low = fraction, f_mid
                f_high *= 0.5
        return fraction

    def _lie_down(self, lean):
        self.phi_B = math.copysign(self.phi_ground, lean)
        self.omega_B = 0.0
        self.omega_W = 0.0
        self._lying = True

    def _lifts_off(self):
        """True when the lean torques on the body (wheel blocked) push it off the ground."""
        return self._lean_torque(self.phi_B) * self.phi_B < 0.0
