"""``singletrack hil check``: the robot on its stand, looked over before a balancing run.

In order: the brick and its firmware, the battery, the on-brick watchdog, the gyro's port
and its reading at rest, the cycle's telegram time against the step, then a short spin of
the reaction wheel (A and B at SPIN_POWER for SPIN_TIME): the tacho must count up, and the
gyro must see the body turn the other way (the model's sign: a positive motor torque on the
wheel turns the body negatively, ``fmus/reaction_wheel_body.py``, and the gyro counts up with
the body's rate, ``fmus/robot.py``). A gyro mounted the other way round is positive feedback
at the first command: the check refuses, naming the parameter to flip.
"""

import statistics
import time

from .link import Link, gyro_counts
from .protocol import UNPLUGGED_FROM, WATCHDOG

MIN_FIRMWARE = (1, 28)  # nbc compiles the watchdog for firmware 1.28 and later
SPIN_POWER, SPIN_TIME = 40, 0.15  # the wheel's spin: power, s (then braked)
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
        tacho, turned = _spin(link, gyro_port - 1)
    except nxt.error.ProtocolError:
        link.drive(0, 0)
        raise
    if tacho < MOVED:
        raise NotReady(f"the wheel's tacho (port A) counted {tacho:+d} degrees at power {SPIN_POWER:+d}; are the wheel "
                       f"motors on ports A and B, and the wheel free to turn?")
    say("motors", f"A and B at power {SPIN_POWER:+d} for {SPIN_TIME:g} s: the tacho counted {tacho:+d} degrees")
    turned = gyro_counts(turned, gyro_reversed) - gyro_counts(0, gyro_reversed)  # as NXTRobot's counts change
    if abs(turned) < MOVED:
        raise NotReady(f"the gyro saw no turn of the body ({turned:+d} counts) as the wheel spun; hold the robot "
                       f"loosely upright, not clamped, and check again")
    if turned > 0:
        flip, again = ("false", "without") if gyro_reversed else ("true", "with")
        raise NotReady(f"the gyro counts up ({turned:+d}) as the wheel spins forward: positive feedback at the first "
                       f"command; it is mounted the other way round for these settings: run with --set "
                       f"robot.gyro_reversed={flip} and check again {again} --gyro-reversed")
    say("gyro sign", f"the body turned against the wheel ({turned:+d} counts): negative feedback")


def _gyro_ports(link) -> list[int]:
    """The sensor ports (1-4) whose analog input reads something: the gyro's candidates."""
    ports = []
    for port in range(4):
        link.set_gyro_mode(port)
        if link.read(port)[1] < UNPLUGGED_FROM:
            ports.append(port + 1)
    return ports


def _spin(link, gyro: int) -> tuple[int, int]:
    """Spin the wheel for SPIN_TIME, then brake: (tacho counted, the gyro's change at its
    largest against the reading before, raw counts)."""
    tacho, before, _ = link.read(gyro)
    link.drive(SPIN_POWER, 0)
    started, changes = time.perf_counter(), []
    try:
        while time.perf_counter() - started < SPIN_TIME:
            now_tacho, raw, _ = link.read(gyro)
            changes.append(raw - before)
    finally:
        link.drive(0, 0)
    return now_tacho - tacho, max(changes, key=abs)
