"""The largest initial lean a closed loop recovers from, by bisection over nonlinear
co-simulations (body + state feedback, with or without a motor).

Saturation models (NOTES.md erratum 9):

- ``torque``: the torque is limited to +-tau_max (the thesis's 4.4: 0.342 N m);
- ``speed``: the NXT motor's measured characteristic (eq. 43, stall torque 0.342 N m at
  U_max) with its no-load speed limit (eq. 42, 14.38 rad/s at U_max);
- ``back-emf``: the DC motor (eq. 1) at U_max, its current limited so that the stall
  torque is tau_max: the torque falls as the wheel speeds up.
"""

import math
import tempfile
from pathlib import Path

import numpy as np

from ..execution import run

SATURATIONS = ("torque", "speed", "back-emf")

_FEEDBACK = """
components:
  body:
    fmu: ReactionWheelBody
    parameters: {{{body}}}
    start: {{phi_B: {angle}, tau_ext: 0, v: 0, alpha: 0, alpha_dot: 0}}
  feedback:
    fmu: StateFeedback
    parameters: {{K_omega_B: {k[0]}, K_phi_B: {k[1]}, K_omega_W: {k[2]}, tau_max: {tau_max},
                 voltage_law: {law}, sample_period: {sample_period}}}
{motor}
connections:
  - body.omega_B -> feedback.omega_B
  - body.phi_B -> feedback.phi_B
  - body.omega_W -> feedback.omega_W
{wiring}
experiment: {{stop: {horizon}, step: 0.001}}
algorithm: jacobi
record: {{variables: [body.phi_B, body.omega_B, body.on_ground, feedback.tau], decimation: 10}}
"""

_MOTOR = {
    "speed": ("  motor:\n    fmu: DCMotor\n    parameters: {{torque_law: 2, speed_limit: true}}\n", 1),
    "back-emf": ("  motor:\n    fmu: DCMotor\n    parameters: {{torque_law: 0, current_limit: true, "
                 "I_max: {current}}}\n", 2),
}
_MOTOR_WIRING = "  - feedback.U -> motor.U\n  - motor.tau -> body.tau\n  - body.omega_rel -> motor.omega\n"


def scenario_text(angle, gain, saturation, tau_max=0.342, horizon=5.0, body=None, sample_period=0.0):
    """The closed loop from ``angle`` as a scenario (what ``singletrack roa`` runs)."""
    body_text = ", ".join(f"{k}: {v}" for k, v in (body or {}).items())
    if saturation == "torque":
        motor, law, wiring = "", 0, "  - feedback.tau -> body.tau\n"
    else:
        template, law = _MOTOR[saturation]
        motor = template.format(current=tau_max / 0.4952)
        wiring = _MOTOR_WIRING
    return _FEEDBACK.format(body=body_text, angle=angle, k=list(map(float, gain)), tau_max=tau_max,
                            law=law, motor=motor.rstrip("\n"), wiring=wiring.rstrip("\n"), horizon=horizon,
                            sample_period=sample_period)


def recovers(angle, gain, saturation, folder: Path, **options) -> bool:
    """True if the loop brings the body from ``angle`` back within 0.01 rad, never touching ground."""
    path = folder / "roa.yaml"
    path.write_text(scenario_text(angle, gain, saturation, **options))
    data = run(path, folder / "out", progress=False).data
    last_second = data["time"] >= data["time"][-1] - 1.0
    return bool(not data["body.on_ground"].any()
                and np.abs(data["body.phi_B"][last_second]).max() < 0.01)


def max_recoverable(gain, saturation, tolerance=1e-4, **options) -> float:
    """The largest recoverable initial lean, rad, to ``tolerance``."""
    with tempfile.TemporaryDirectory(prefix="singletrack_roa_") as folder:
        low, high = 0.0, math.pi / 2 - 0.01
        if not recovers(tolerance, gain, saturation, Path(folder), **options):
            return 0.0
        while high - low > tolerance:
            middle = 0.5 * (low + high)
            if recovers(middle, gain, saturation, Path(folder), **options):
                low = middle
            else:
                high = middle
        return low
