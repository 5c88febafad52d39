"""``singletrack hil check`` (issue 16, item 4) against the simulated brick through nxt-python:
a sound robot passes; a gyro mounted the other way round (the twin's ``gyro_reversed``), a
wheel motor B mounted mirrored (``b_reversed``), a gyro on another port, a brick without
the watchdog are refused in one line naming the fix; the flip it names balances the
reversed robot."""

import re

import cosim
import pytest

from helpers import cli, cosim_root, on_a_loaded_machine, wait_for
from hil.twin import Twin, TwinSettings

pytestmark = pytest.mark.realtime


@pytest.fixture
def brick():
    """``brick(watchdog=True, **settings)``: a simulated brick, the on-brick watchdog started on it."""
    made = []

    def make(watchdog=True, **settings):
        made.append(Twin(TwinSettings(**{"port": 0, "latency": 0.005, "jitter": 0.001, **settings})).start())
        if watchdog:
            code, _, err = cli("hil", "watchdog", "--server-port", made[-1].port)
            assert code == 0, err
        return made[-1]
    yield make
    for twin in made:
        twin.stop()


def check(twin, *options):
    return cli("hil", "check", "--server-port", twin.port, *options)


def test_a_sound_robot_passes_every_check(brick):
    twin = brick()
    code, out, err = check(twin)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert [line.split("  ")[0] for line in lines] == ["brick", "battery", "watchdog", "gyro", "link", "motors",
                                                       "gyro sign", "drive", "ready"], out
    assert "NXT-twin, firmware 1.31" in lines[0] and "8.2" in lines[1] and "watchdog.rxe runs" in lines[2]
    assert "on sensor port 1, at rest 59" in lines[3], "the twin's offset, 595 counts"
    assert re.search(r"A alone at power \+60 for 0.15 s: its tacho counted \+\d+ degrees, B's \(geared to it\) "
                     r"\+\d+: the same way", lines[5]), lines[5]
    assert "negative feedback" in lines[6]
    assert re.search(r"C alone at power \+60 for 0.15 s: its tacho counted \+\d+ degrees", lines[7]), lines[7]
    def stopped():
        with twin.plant.lock:
            return twin.plant.power == {0: 0, 1: 0, 2: 0}
    assert wait_for(stopped, 1.0), "the spin ended braked (a command without reply: it lands a moment later)"


def test_a_gyro_mounted_the_other_way_round_is_refused_naming_the_parameter(brick):
    twin = brick(gyro_reversed=True)
    code, out, err = check(twin)
    assert code == 1 and "gyro sign" not in out
    assert err.count("\n") == 1 and err.startswith("singletrack: the gyro counts up (+"), err
    assert "run with --set robot.gyro_reversed=true and check again with --gyro-reversed" in err
    twin.stop()
    twin = brick(gyro_reversed=True)  # a fresh robot on its stand
    code, out, err = check(twin, "--gyro-reversed")
    assert code == 0 and "negative feedback" in out, err


def test_a_wheel_motor_mounted_mirrored_is_refused_before_the_gyro_and_the_drive_motor_are_tried(brick):
    """A alone turns the wheel; B's tacho, back-driven through the gears, counts the other way:
    the check says to turn B round (no setting mends it), and every motor is left at 0."""
    twin = brick(b_reversed=True)
    code, out, err = check(twin)
    assert code == 1 and "motors" not in out and "gyro sign" not in out, out
    assert err.count("\n") == 1, err
    assert re.match(r"singletrack: motor B's tacho counted -\d+ degrees as A turned the wheel \+\d+: B is mounted "
                    r"mirrored to A, so at the same power they fight; no setting mends it \(A and B get one "
                    r"power\): turn motor B round on the robot, the same way as A, and check again$", err), err
    with twin.plant.lock:
        assert twin.plant.tacho(2) == 0, "the drive motor was not tried"
    assert wait_for(lambda: twin.plant.power == {0: 0, 1: 0, 2: 0}, 1.0)


def test_the_flip_it_names_balances_the_reversed_robot(brick, tmp_path):
    twin = brick(gyro_reversed=True)
    scenario = on_a_loaded_machine(cosim_root() / "scenarios" / "hil_balance.yaml")
    results = cosim.run(scenario, tmp_path, stop_time=6.0, progress=False,
                        set_values={"robot.server_port": twin.port, "robot.gyro_reversed": True,
                                    "controller.calibration_time": 2.0})
    assert results["controller.fallen"][-1] == 0, "upright 4 s after the calibration"
    with twin.plant.lock:  # the brick's own truth, within the run (once its motors stop the robot falls)
        start = twin.plant.release_time
        balancing = [ground for t, _, ground in twin.plant.history if start <= t <= start + 3.0]
    assert balancing and not any(balancing), "upright for the 3 s after the release"


def test_a_gyro_on_another_port_is_named(brick):
    code, _, err = check(brick(), "--gyro-port", "3")
    assert (code, err) == (1, "singletrack: no gyro on sensor port 3 (it is on port 1: set robot.gyro_port=1)\n")


def test_a_brick_without_the_watchdog_is_told_how_to_start_it(brick):
    twin = brick(watchdog=False)
    code, out, err = check(twin)
    assert code == 1 and "battery" in out and "watchdog" not in out
    assert "the watchdog does not run on the brick" in err and "singletrack hil watchdog" in err
    with twin.plant.lock:
        assert not twin.plant.touched, "no motor ran"
