"""``singletrack hil check``: the robot on its stand, looked over before a balancing run.

In order: the brick and its firmware, the battery, the on-brick watchdog, the gyro's port
and its reading at rest, the cycle's telegram time against the step, then two short spins
(SPIN_POWER for SPIN_TIME each, then braked). Motor A alone turns the reaction wheel: A's
tacho must count up, and B's, its shaft back-driven through the gears (B braked, as the
adapter leaves it), the same way; B mounted mirrored would fight A at every command, which
no setting mends (the adapter gives A and B one power, in one command where the firmware
takes A+B, or all three ports at once: the fewest telegrams): the check says to turn B round. The gyro must see the body turn the other way
(the model's sign: a positive motor torque on the wheel turns the body negatively,
``fmus/reaction_wheel_body.py``, and the gyro counts up with the body's rate,
``fmus/robot.py``); a gyro mounted the other way round is positive feedback at the first
command: the check refuses, naming the parameter to flip. Then the drive motor C alone,
the rear wheel lifted: its tacho must count up; the owner sees which way positive power
turns the rear wheel.
"""

import statistics
import time

from .link import A, B, C, Link, gyro_counts
from .protocol import UNPLUGGED_FROM, WATCHDOG

MIN_FIRMWARE = (1, 28)  # nbc compiles the watchdog for firmware 1.28 and later
SPIN_POWER, SPIN_TIME = 60, 0.15  # a spin of one motor: power, s (then braked)
REST_READS = 40  # gyro readings at rest
MOVED = 5  # counts (gyro) or degrees (tacho) a reading must move by to count as motion


class NotReady(Exception):
    """A check failed: the message says what and which setting or action fixes it."""


def check(brick, timeout: float, gyro_port: int, gyro_reversed: bool, step: float, min_battery: float, say):
    """Look the robot over with NXTRobot's settings; ``say(name, finding)`` for each check that
    passes; NotReady at the first that fails."""
    import nxt.error
    name = brick.get_device_info()[0]
    _, firmware = brick.get_firmware_version()
    if firmware < MIN_FIRMWARE:
        raise NotReady(f"firmware {firmware[0]}.{firmware[1]:02d} is older than {MIN_FIRMWARE[0]}.{MIN_FIRMWARE[1]}; "
                       f"update it (LEGO's 1.31, or the NBC/NXC enhanced one)")
    say("brick", f"{name}, firmware {firmware[0]}.{firmware[1]:02d}")
    link = Link(brick)
    link.start(timeout)
    battery = link.battery()
    if battery < min_battery:
        raise NotReady(f"battery {battery:.2f} V is below min_battery {min_battery} V; charge it")
    say("battery", f"{battery:.2f} V (min_battery {min_battery:g} V)")
    problem = link.watchdog_problem("robot")
    if problem:
        raise NotReady(problem)
    say("watchdog", f"{WATCHDOG} runs")
    found = _gyro_ports(link)
    if gyro_port not in found:
        where = f"it is on port {found[0]}: set robot.gyro_port={found[0]}" if found else "no port has a sensor"
        raise NotReady(f"no gyro on sensor port {gyro_port} ({where})")
    rest = [link.read(gyro_port - 1)[1] for _ in range(REST_READS)]
    say("gyro", f"on sensor port {gyro_port}, at rest {statistics.mean(rest):.1f} counts "
                f"(sd {statistics.pstdev(rest):.1f})")
    link.measure(gyro_port - 1)
    problem = link.budget_problem(step, "robot")
    if problem:
        raise NotReady(problem)
    say("link", f"{link.describe()}; it fits a {step:g} s step")
    try:
        wheel, turned = _spin(link, A, gyro_port - 1)
        _check_wheel_motors(wheel[A], wheel[B])
        say("motors", f"A alone at power {SPIN_POWER:+d} for {SPIN_TIME:g} s: its tacho counted {wheel[A]:+d} "
                      f"degrees, B's (geared to it) {wheel[B]:+d}: the same way")
        _check_gyro_sign(turned, gyro_reversed)
        say("gyro sign", f"the body turned against the wheel ({_as_counted(turned, gyro_reversed):+d} counts): "
                         f"negative feedback")
        drive, _ = _spin(link, C, gyro_port - 1)
    except nxt.error.ProtocolError:
        link.drive(0, 0)
        raise
    if drive[C] < MOVED:
        raise NotReady(f"the drive motor's tacho (port C) counted {drive[C]:+d} degrees at power {SPIN_POWER:+d}; is "
                       f"it on port C, and the rear wheel lifted off the ground?")
    say("drive", f"C alone at power {SPIN_POWER:+d} for {SPIN_TIME:g} s: its tacho counted {drive[C]:+d} degrees; "
                 f"the way the rear wheel turned is the way a positive U_drive drives")


def _check_wheel_motors(a: int, b: int):
    """A's tacho counted ``a`` degrees at power, B's ``b`` back-driven: both up, or NotReady."""
    if a < MOVED:
        raise NotReady(f"motor A's tacho counted {a:+d} degrees at power {SPIN_POWER:+d}; is the wheel motor on port "
                       f"A, and the wheel free to turn?")
    if abs(b) < MOVED:
        raise NotReady(f"motor B's tacho counted {b:+d} degrees as A turned the wheel {a:+d}; is the second wheel "
                       f"motor on port B, geared to the wheel?")
    if b < 0:
        raise NotReady(f"motor B's tacho counted {b:+d} degrees as A turned the wheel {a:+d}: B is mounted mirrored "
                       f"to A, so at the same power they fight; no setting mends it (A and B get one power): turn "
                       f"motor B round on the robot, the same way as A, and check again")


def _as_counted(raw_change: int, gyro_reversed: bool) -> int:
    """A change of the raw gyro counts as NXTRobot's counts change."""
    return gyro_counts(raw_change, gyro_reversed) - gyro_counts(0, gyro_reversed)


def _check_gyro_sign(raw_change: int, gyro_reversed: bool):
    """The gyro's change as the wheel spun forward: down (negative feedback), or NotReady."""
    turned = _as_counted(raw_change, gyro_reversed)
    if abs(turned) < MOVED:
        raise NotReady(f"the gyro saw no turn of the body ({turned:+d} counts) as the wheel spun; hold the robot "
                       f"loosely upright, not clamped, and check again")
    if turned > 0:
        flip, again = ("false", "without") if gyro_reversed else ("true", "with")
        raise NotReady(f"the gyro counts up ({turned:+d}) as the wheel spins forward: positive feedback at the first "
                       f"command; it is mounted the other way round for these settings: run with --set "
                       f"robot.gyro_reversed={flip} and check again {again} --gyro-reversed")


def _gyro_ports(link) -> list[int]:
    """The sensor ports (1-4) whose analog input reads something: the gyro's candidates."""
    ports = []
    for port in range(4):
        link.set_gyro_mode(port)
        if link.read(port)[1] < UNPLUGGED_FROM:
            ports.append(port + 1)
    return ports


def _spin(link, port: int, gyro: int) -> tuple[dict, int]:
    """Motor ``port`` alone at SPIN_POWER for SPIN_TIME, then every motor braked: (each motor's
    tacho change by port, degrees; the gyro's change at its largest against the reading
    before, raw counts)."""
    before = {motor: link.tacho(motor) for motor in (A, B, C)}
    _, rest, _ = link.read(gyro)
    link.run_alone(port, SPIN_POWER)
    started, changes = time.perf_counter(), []
    try:
        while time.perf_counter() - started < SPIN_TIME:
            changes.append(link.read(gyro)[1] - rest)
    finally:
        link.drive(0, 0)
    return {motor: link.tacho(motor) - before[motor] for motor in (A, B, C)}, max(changes, key=abs)
