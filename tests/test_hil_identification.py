"""Identifying one's own robot on the hardware: the HIL identification scenarios run against a
simulated brick in its own process whose robot is 10-15 % off our defaults, then
``singletrack identify --hil robot`` on their logs must find the brick's values, not ours."""

import math
import re

import numpy as np
import pytest
import yaml

import cosim
from fmus import robot
from helpers import cli, console_script, cosim_root, start_brick, stop_brick

pytestmark = pytest.mark.realtime

SCENARIOS = cosim_root() / "scenarios"
#: The robot the brick simulates: body and motors unlike fmus/robot.py's (percent off in brackets).
BODY = {"J_B": 0.046, "J_W": 0.0104, "k_B": 0.46, "l_1": 0.096}  # +15, +13, +15, -12
MOTOR = {"k_e": 0.62, "k_t": 0.62, "R": 12.2}  # +9, +9, +15
MASS = robot.BODY["m_B"] + robot.BODY["m_W"]
#: The brick for each experiment: the robot hanging (and pushed: held at 0.5 rad from straight
#: down, let go 1 s after the run connects), or its body clamped on the stand. Each on a USB
#: link without jitter (12 ms a request, not 12 to 15): the swing's 40 ms step leaves its two
#: replies 32 ms, which a loaded machine's late wake-ups took from the jittered link (32.5 ms
#: measured beside two busy loops and another suite). (On an 8 ms link the swing's period came
#: out 5.4 % long, not understood yet.)
LINK = ["--jitter", "0"]
BRICKS = {"hanging": [*LINK, "--hanging"], "swing": [*LINK, "--hanging", "--phi0", "0.5", "--release-at", "1.0"],
          "motor": [*LINK, "--clamped", *(f"--set=motor.{k}={v}" for k, v in MOTOR.items())]}


@pytest.fixture
def brick():
    """Start the simulated brick of an experiment in its own process, as a real brick is: its port."""
    started = []

    def start(experiment):
        process, port = start_brick([console_script("singletrack"), "twin", "--port", "0", *BRICKS[experiment],
                                     *(f"--set=body.{k}={v}" for k, v in BODY.items())])
        started.append(process)
        return port
    yield start
    for process in started:
        stop_brick(process)


def play(experiment, port, folder):
    """The HIL identification scenario of ``experiment`` against the brick on ``port``: its log
    (the watchdog's upload is test_hil's)."""
    cosim.run(SCENARIOS / f"hil_identification_{experiment}.yaml", folder / "run", progress=False,
              set_values={"robot.server_port": port, "robot.require_watchdog": False})
    return folder / "run" / "result.csv"


def identify(log, folder, *options):
    """``singletrack identify LOG --hil robot OPTIONS``: (its report, the parameters it wrote)."""
    code, out, err = cli("identify", log, "--hil", "robot", "-o", folder / "identified", *options)
    assert code == 0, err
    written = yaml.safe_load((folder / "identified" / "parameters.yaml").read_text())["components"]
    return out, {name: value for each in written.values() for name, value in each["parameters"].items()}


def test_the_hanging_robot_driven_by_a_prbs_gives_the_brick_s_body_not_our_defaults(brick, tmp_path):
    log = play("hanging", brick("hanging"), tmp_path)
    report, found = identify(log, tmp_path, "--model", "greybox")
    # measured 2026-12-16 (benchmarks/hil_identification.py, 6 rounds on a machine at load 2 to
    # 6): J_B +3.3..+4.8 %, J_W +1.0..+2.7 %, k_B -1.0..+0.5 %, l_1 +1.2..+3.1 %. Of J_B's, +1.6 %
    # is the brick's own plant (a co-simulation at 1 ms: offline, sampled at the rows' times) and
    # about +2 % its battery sagging within a step (without the sag, measured); the same fit
    # taking the rows' times as the samples' moments is 35 % off in J_B.
    # The brick handles each telegram as the robot was when it arrived (hil/twin.py), so a busy
    # machine that reads it late no longer shifts the samples: beside two to four CPU hogs,
    # measured 2026-12-25 over 14 runs, J_B +1.9..+5.0 %, J_W +1.2..+3.5 %, k_B -1.1..+0.9 %,
    # l_1 +0.3..+4.2 % (before: up to J_B +7.5 %, J_W +6.8 %, l_1 +5.7 %).
    for name, tolerance in {"J_B": 0.08, "J_W": 0.06, "k_B": 0.03, "l_1": 0.06}.items():
        assert found[name] == pytest.approx(BODY[name], rel=tolerance), name
        assert abs(found[name] - BODY[name]) < abs(found[name] - robot.BODY[name]), f"{name}: nearer our default"
    # Its 95 % intervals (+-1 to +-3 %) cover the gyro's noise and drift, not these few percent
    # of model error: J_B's misses the brick's value in every run, so none is asserted (README).


def test_the_free_swing_gives_the_period_and_the_centre_of_gravity(brick, tmp_path):
    log = play("swing", brick("swing"), tmp_path)
    report, found = identify(log, tmp_path, "--model", "pendulum", "--inertia", BODY["J_B"], "--mass", MASS)
    period = float(re.search(r"undamped swing period (\S+) s", report).group(1))
    true_period = 2 * math.pi * math.sqrt(BODY["J_B"] / (MASS * robot.G * BODY["l_1"]))
    # damped at zeta 0.76, seen by a gyro of 1-count steps every 40 ms: measured over 10 runs the
    # period -1.2..+2.4 % (+1.0 % of it the swing's 0.5 rad, in the true lean), l -4.7..+2.4 %;
    # without the link's jitter beside two busy loops (2026-12-25) +1.9, +3.6 % and -3.7, -6.9 %
    assert period == pytest.approx(true_period, rel=0.05)
    assert found["l_1"] == pytest.approx(BODY["l_1"], rel=0.09)


def test_the_motor_curves_come_from_voltage_steps_on_the_clamped_robot(brick, tmp_path):
    log = play("motor", brick("motor"), tmp_path)
    data = np.genfromtxt(log, delimiter=",", names=True, deletechars="")
    assert np.ptp(data["robot.gyro_counts"]) < 10, "the body stayed clamped"
    _, curve = identify(log, tmp_path / "no_load", "--model", "motor-no-load")
    k_e = robot.back_emf_constant(curve["s1"], curve["s0"], robot.MOTOR["U_max"])
    assert k_e == pytest.approx(MOTOR["k_e"], rel=0.04)  # measured -0.8..-1.1 %
    assert abs(k_e - MOTOR["k_e"]) < 0.5 * abs(robot.MOTOR["k_e"] - MOTOR["k_e"]), "not our default"
    _, stall = identify(log, tmp_path / "stall", "--model", "motor-stall", "--set", f"J_W={BODY['J_W']}")
    assert "c3" not in stall, "c3 from the spin-ups is reported, not written"
    assert stall["c1"] == pytest.approx(MOTOR["R"] / MOTOR["k_t"], rel=0.05)  # R / k_t; measured -0.3..+3.1 %


def test_a_log_without_the_adapter_s_timing_is_one_line(tmp_path):
    log = tmp_path / "old.csv"
    log.write_text("time,robot.U,robot.gyro_counts,robot.encoder_count\n" +
                   "".join(f"{0.05 * k:g},1.0,595,{k}\n" for k in range(100)))
    code, out, err = cli("identify", log, "--model", "greybox", "--hil", "robot", "-o", tmp_path / "out")
    assert code != 0 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert str(log) in err and "robot.gyro_time" in err and "hil_identification.yaml" in err
