"""The motor curves from the robot's own sensors: a HIL log of voltage steps, each from rest,
on the reaction wheel's motors with the body clamped (``scenarios/hil_identification_motor.yaml``).

Each step's tacho, against the moments it was read, is fitted by a first-order spin-up from
rest, angle = c + w (s - T (1 - exp(-s / T))), s the time since the command was sent:

- no-load speed (eq. 42): w, the speed the wheel tends to, beside the voltage over the step's
  second half (the battery sags less once the current has fallen);
- stall curve (eq. 43): at the step's start the wheel is at rest, so the motors give their
  stall torque for the voltage then; the starting acceleration w / T times the wheel's
  inertia J_W (given) is that torque. It is only as good as J_W, and a first-order model
  smooths over the driver's drop, largest at the start's high current (c3 comes out low).
"""

import math
from dataclasses import dataclass

import numpy as np

from cosim.errors import UserError
from fmus import robot

RADIANS_PER_COUNT = 2 * math.pi / robot.ENCODER_COUNTS
MIN_ROWS = 6  # of a step: enough tacho readings to fit its spin-up


@dataclass
class SpinUp:
    switched: float  # s, when the step's first command was sent
    voltage: float  # V, the mean voltage applied over the step's second half, near the no-load speed
    starting_voltage: float  # V, the first command's: the voltage at stall
    speed: float  # rad/s, the speed the wheel tends to
    lag: float  # s, the spin-up's time constant


def spin_ups(log: dict, source) -> list:
    """The spin-up of each voltage step from rest in the HIL ``log`` (a run of rows with a
    voltage applied after one without)."""
    on = log["voltage"] != 0
    starts = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    ends = [start + int(np.argmin(on[start:])) if not on[start:].all() else len(on) for start in starts]
    found = [_spin_up(log, slice(start, end)) for start, end in zip(starts, ends) if end - start >= MIN_ROWS]
    if len(found) < 3:
        raise UserError(f"{source}: {len(found)} voltage steps from rest of {MIN_ROWS} or more rows; the motor "
                        f"curves need 3 or more, as scenarios/hil_identification_motor.yaml records them")
    return found


def _spin_up(log: dict, rows: slice) -> SpinUp:
    from scipy.optimize import curve_fit

    def model(s, offset, speed, lag):
        return offset + speed * (s - lag * (1.0 - np.exp(-s / lag)))

    switched = float(log["command_time"][rows.start])
    since = log["tacho_time"][rows] - switched
    angle = (log["tacho"][rows] - log["tacho"][rows.start - 1]) * RADIANS_PER_COUNT  # from the rest before
    final = float(np.polyfit(since[-3:], angle[-3:], 1)[0])
    try:
        (_, speed, lag), _ = curve_fit(model, since, angle, p0=[0.0, final, 0.1],
                                       bounds=([-1.0, 0.0, 1e-3], [1.0, np.inf, 10.0]))
    except RuntimeError:
        raise UserError(f"the step at {switched:.2f} s does not look like a spin-up from rest") from None
    voltage = log["voltage"][rows]
    return SpinUp(switched, float(np.mean(voltage[len(voltage) // 2:])), float(voltage[0]), float(speed), float(lag))


def no_load_points(spins: list) -> tuple:
    """(voltage, no-load speed in rad/s) of each step."""
    return np.array([spin.voltage for spin in spins]), np.array([spin.speed for spin in spins])


def stall_points(spins: list, wheel_inertia: float, n_motors: int = robot.WHEEL_MOTORS) -> tuple:
    """(one motor's torque in N m at each step's start, the voltage then)."""
    return (np.array([wheel_inertia * spin.speed / spin.lag / n_motors for spin in spins]),
            np.array([spin.starting_voltage for spin in spins]))
