"""Linear models of thesis 2.2-2.4 as python-control state-space systems.

All take a parameter dict (the names of the FMUs' parameters, SI units) and default to
the FMUs' defaults (Table 4). ``thesis=True`` reproduces the thesis's own numbers: g = 9.81
and the mass moment (m_B + m_W) l (docs/thesis-errata.md, erratum 1).
"""

import control
import numpy as np

from fmus import robot

BODY = {**robot.BODY, "g": robot.G, **robot.GEOMETRY}
GYROSCOPE = robot.GYROSCOPE
#: The wheel's motors as the DCMotor FMU has them: Table 5's constants, the two geared together.
MOTORS = {**{k: robot.MOTOR[k] for k in ("k_t", "k_e", "R")}, "n_motors": robot.WHEEL_MOTORS}
MODELS = ("reaction-wheel", "reaction-wheel-motor", "gyroscopic", "planar")


def parameters(overrides: dict | None = None, thesis: bool = False) -> dict:
    """The body's parameters with ``overrides``; with ``thesis`` g = 9.81 as eq. 51 used."""
    values = {**BODY, **GYROSCOPE, **MOTORS, **(overrides or {})}
    if thesis:
        values["g"] = 9.81
    return values


def mass_moment(p: dict) -> float:
    """m_B l_1 + m_W (l_1 + l_2): the gravity torque per unit sin(phi_B) divided by g."""
    return p["m_B"] * p["l_1"] + p["m_W"] * (p["l_1"] + p["l_2"])


def reaction_wheel(p: dict) -> control.StateSpace:
    """Eq. 19: states [omega_B, phi_B, omega_W], input tau (wheel torque), output phi_B."""
    J_B, J_W, k_B, k_W = p["J_B"], p["J_W"], p["k_B"], p["k_W"]
    A = [[-(k_B + k_W) / J_B, p["g"] * mass_moment(p) / J_B, k_W / J_B],
         [1.0, 0.0, 0.0],
         [k_W / J_W, 0.0, -k_W / J_W]]
    B = [[-1.0 / J_B], [0.0], [1.0 / J_W]]
    return control.ss(A, B, [[0.0, 1.0, 0.0]], [[0.0]], inputs=["tau"], outputs=["phi_B"],
                      states=["omega_B", "phi_B", "omega_W"], name="reaction_wheel")


def reaction_wheel_motor(p: dict) -> control.StateSpace:
    """Eq. 19 driven through the DC motors (eq. 1 without inductance): the torque is
    v - c omega_rel with c = n k_t k_e / R, the input v = n k_t U / R the stall torque of the
    voltage U. For loops too slow to compensate the back-EMF once a period (BalanceController
    voltage_law motor_in_design)."""
    system = reaction_wheel(p)
    damping = p["n_motors"] * p["k_t"] * p["k_e"] / p["R"]
    A = system.A - system.B @ (damping * np.array([[-1.0, 0.0, 1.0]]))
    return control.ss(A, system.B, system.C, system.D, inputs=["v"], outputs=["phi_B"],
                      states=["omega_B", "phi_B", "omega_W"], name="reaction_wheel_motor")


def gyroscopic(p: dict) -> control.StateSpace:
    """Eq. 25: states [omega_B, phi_B, phi_G], input omega_G (gimbal rate), output phi_B."""
    J_B, k_B = p["J_B"], p["k_B"]
    A = [[-k_B / J_B, p["g"] * mass_moment(p) / J_B, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    B = [[-p["J_S"] * p["omega_S"] / J_B], [0.0], [1.0]]
    return control.ss(A, B, [[0.0, 1.0, 0.0]], [[0.0]], inputs=["omega_G"], outputs=["phi_B"],
                      states=["omega_B", "phi_B", "phi_G"], name="gyroscopic")


def planar(p: dict, v: float) -> control.StateSpace:
    """Eq. 34 corrected (docs/thesis-errata.md, erratum 6): the reaction-wheel model in forward motion.

    States [omega_B, phi_B, omega_W, alpha], inputs [tau, alpha_dot], output phi_B. The
    steering forcing enters once: M (v^2/a) alpha and M (b v / a) alpha_dot.
    """
    J_B, J_W, k_B, k_W, a = p["J_B"], p["J_W"], p["k_B"], p["k_W"], p["a"]
    M = mass_moment(p)
    A = [[-(k_B + k_W) / J_B, p["g"] * M / J_B, k_W / J_B, -M * v * v / (a * J_B)],
         [1.0, 0.0, 0.0, 0.0],
         [k_W / J_W, 0.0, -k_W / J_W, 0.0],
         [0.0, 0.0, 0.0, 0.0]]
    B = [[-1.0 / J_B, -M * p["b"] * v / (a * J_B)], [0.0, 0.0], [1.0 / J_W, 0.0], [0.0, 1.0]]
    return control.ss(A, B, [[0.0, 1.0, 0.0, 0.0]], [[0.0, 0.0]], inputs=["tau", "alpha_dot"],
                      outputs=["phi_B"], states=["omega_B", "phi_B", "omega_W", "alpha"], name="planar")


def thesis_reaction_wheel() -> control.StateSpace:
    """Eq. 51 as the thesis computed it: Table 4, g = 9.81, (m_B + m_W) l."""
    return reaction_wheel(parameters(thesis=True))  # l_2 = 0: m_B l_1 + m_W l = (m_B + m_W) l


#: The thesis's gain for u = -K x, recovered from its closed loop A_C (eq. 52):
#: K = (A_C[0] - A[0]) / 25 = (A[2] - A_C[2]) / 108.6957.
THESIS_GAIN = np.array([-0.30842, -4.32037, -4.2e-5])


def model(name: str, p: dict, v: float = 0.0) -> control.StateSpace:
    """One of :data:`MODELS` by name."""
    if name == "reaction-wheel":
        return reaction_wheel(p)
    if name == "reaction-wheel-motor":
        return reaction_wheel_motor(p)
    if name == "gyroscopic":
        return gyroscopic(p)
    return planar(p, v)
