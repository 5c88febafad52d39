"""Hardware in the loop end to end: the master, the BalanceController FMU, the NXTRobot FMU,
nxt-python's socket backend and the simulated brick, in real time at USB and Bluetooth latency."""

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

import cosim
from helpers import (cli, console_script, cosim_root, on_a_loaded_machine, scenario_file, start_brick, stop_brick,
                     wait_for)
from hil.twin import Twin, TwinSettings
from hil.watchdog import TIMEOUT

pytestmark = pytest.mark.realtime

SCENARIO = cosim_root() / "scenarios" / "hil_balance.yaml"
LOADED = on_a_loaded_machine(SCENARIO)  # for the runs whose subject is not the loop's timing
BLUETOOTH = cosim_root() / "scenarios" / "hil_balance_bluetooth.yaml"
ROBOT = cosim_root() / "scenarios" / "params" / "hil_robot.yaml"
STRICT_BRICK = Path(__file__).parent / "strict_brick.py"
LEAN = 0.0524  # 3 degrees
CALIBRATION, BALANCING = 2.0, 6.0  # s of a balancing run: the gyro's calibration, then up from the release


def install_watchdog(port):
    """The on-brick watchdog uploaded to the simulated brick on ``port`` and started, through nxt-python."""
    from hil.link import connect
    from hil.watchdog import install
    with connect("socket", 2.0, "the simulated brick", server_port=port) as brick:
        install(brick)


class Watched:
    """A simulated brick, its true lean history kept by its own plant (the test adds no load);
    with ``watchdog`` the on-brick watchdog runs on it."""

    def __init__(self, watchdog=False, **settings):
        self.twin = Twin(TwinSettings(**{"port": 0, "latency": 0.012, "jitter": 0.003, **settings})).start()
        self.watchdog = watchdog
        if watchdog:
            install_watchdog(self.twin.port)

    @property
    def released(self):
        """(time, phi_B, on_ground) since the stand let go."""
        plant = self.twin.plant
        with plant.lock:
            start = plant.release_time
            return [] if start is None else [h for h in plant.history if h[0] >= start]

    @property
    def power(self):
        with self.twin.plant.lock:
            return dict(self.twin.plant.power)

    def close(self):
        self.twin.stop()


@pytest.fixture
def watched():
    made = []

    def make(**settings):
        made.append(Watched(**settings))
        return made[-1]
    yield make
    for item in made:
        item.close()


def values(robot, **more):
    """The run's settings for the Watched ``robot``: it requires the watchdog where it runs."""
    return {"robot.server_port": robot.twin.port, "robot.require_watchdog": robot.watchdog,
            "controller.calibration_time": 2.0, **more}


def twin_process(link):
    return [console_script("singletrack"), "twin", "--link", link]


def strict_brick_process(per_telegram, *more):
    """The second simulated brick (tests/strict_brick.py): one telegram per read, time per telegram."""
    return [sys.executable, str(STRICT_BRICK), "--per-telegram", str(per_telegram), *map(str, more)]


def balance_against_a_brick_process(scenario, folder, brick_command, watchdog):
    """Run ``scenario`` from 3 deg against a simulated brick in its own process, as a real brick
    is (in this one it would share the GIL with the master and the test's load would become the
    robot's), the on-brick watchdog started first if ``watchdog``: (results, the brick's true
    history after the release)."""
    history = folder / "brick.csv"
    brick, port = start_brick(brick_command + ["--port", "0", "--phi0", str(LEAN), "--history", str(history)])
    try:
        if watchdog:
            install_watchdog(port)
        results = cosim.run(on_a_loaded_machine(scenario), folder, stop_time=CALIBRATION + BALANCING, progress=False,
                            set_values={"robot.server_port": port, "robot.require_watchdog": watchdog,
                                        "controller.calibration_time": CALIBRATION, "controller.phi_B_initial": LEAN})
    finally:
        stop_brick(brick)
    true = np.genfromtxt(history, delimiter=",", names=True)
    assert (true["power_A"][-1], true["power_B"][-1]) == (0, 0), "the motors stopped at the end"
    return results, true[true["released"] == 1]


def assert_balanced(released):
    """The true lean after the release: BALANCING s up, within bounds (then the run ends, the
    motors stop). From 3 degrees the loop settles within about a second."""
    assert released.size and released["time"][-1] - released["time"][0] > BALANCING - 1.0, "balancing after the release"
    released = released[released["time"] < released["time"][0] + BALANCING - 1.0]
    assert not released["on_ground"].any(), "it never fell"
    # measured over runs on this machine: at most 0.053 rad (it leans on for one delay after the
    # release, then comes back), rms 0.007 (USB) and 0.008 (Bluetooth)
    assert np.abs(released["phi_B"]).max() < 0.12
    assert np.sqrt(np.mean(released["phi_B"] ** 2)) < 0.04


@pytest.mark.parametrize("link, scenario, step, latency", [
    ("usb", SCENARIO, 0.05, (20, 60)), ("bluetooth", BLUETOOTH, 0.1, (55, 100))])
def test_the_delay_aware_design_balances_from_3_degrees(tmp_path, link, scenario, step, latency):
    """With the on-brick watchdog running, as on the robot: it never stops a run that keeps its period."""
    results, released = balance_against_a_brick_process(scenario, tmp_path, twin_process(link), watchdog=True)
    assert_balanced(released)
    figures = results.summary["real_time"]["components"]["robot"]
    assert latency[0] < figures["latency_median_ms"] < latency[1] and figures["steps"] == round((CALIBRATION + BALANCING) / step)
    assert figures["latency_median_ms"] <= figures["latency_p95_ms"] <= figures["latency_max_ms"]
    assert figures["command_delay_median_ms"] < 1000 * step, "the command acts within the period"
    assert len(read_csv(str(results.csv))) == round((CALIBRATION + BALANCING) / step) + 1


def test_a_link_drop_stops_the_motors_reports_and_keeps_the_log(watched, tmp_path):
    """The adapter cannot reach a dropped brick: the on-brick watchdog stops its motors."""
    robot = watched(watchdog=True, phi0=0.0, drop_at=4.0)
    with pytest.raises(cosim.RunError, match="lost the link to the brick") as caught:
        cosim.run(LOADED, tmp_path, stop_time=8.0, progress=False, set_values=values(robot))
    assert f"kept in {tmp_path / 'failed'}" in str(caught.value)
    data = read_csv(str(tmp_path / "failed" / "result.csv"))
    assert 2.0 < data["time"][-1] < 5.5  # 4 s of wall clock (a loaded machine's run lags it)
    assert wait_for(lambda: robot.power == {0: 0, 1: 0, 2: 0}, TIMEOUT + 1.0), "the brick's motors stopped"


def test_an_error_status_stops_the_motors_in_one_clear_line_and_keeps_the_log(watched, tmp_path):
    robot = watched(phi0=0.0, sensor_fault_at=4.0)  # no watchdog runs: it cannot be what stops them
    with pytest.raises(cosim.RunError, match=r"the brick refused a request at t=\S+ s: communication bus error"):
        cosim.run(LOADED, tmp_path, stop_time=8.0, progress=False, set_values=values(robot))
    assert robot.power == {0: 0, 1: 0, 2: 0}, "the adapter stopped the motors"
    # kept up to the fault, 4 s of wall clock after the first connection (on a loaded machine
    # the run's clock may lag the wall's by a second)
    assert 2.0 < read_csv(str(tmp_path / "failed" / "result.csv"))["time"][-1] < 5.5


def test_ctrl_c_stops_the_simulated_brick_even_where_it_started_ignored():
    """A script's background job starts with SIGINT ignored, and Python leaves it so; the
    brick, like every command, handles Ctrl-C itself."""
    brick = subprocess.Popen([console_script("singletrack"), "twin", "--port", "0"], stdout=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        assert "127.0.0.1:" in brick.stdout.readline()
        brick.send_signal(signal.SIGINT)
        brick.communicate(timeout=30)
        assert brick.returncode == 0
    finally:
        brick.kill()


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_motors_and_keeps_the_log(watched, tmp_path, stop_signal):
    robot = watched(phi0=0.0)
    settings = values(robot)
    scenario = scenario_file(tmp_path, LOADED)
    command = [console_script("singletrack"), "run", str(scenario), "-o", str(tmp_path), "--stop-time", "20"]
    for name, value in settings.items():
        command += ["--set", f"{name}={value}"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    started = wait_for(lambda: any(robot.power.values()) or process.poll() is not None, 30)
    assert started and process.poll() is None, f"the motors never started: {process.communicate()[1]}"
    os.killpg(process.pid, stop_signal)  # to the process group, as a terminal's Ctrl-C or a supervisor does
    _, stderr = process.communicate(timeout=30)
    stopped_at = time.time()
    assert process.returncode == 130 and "interrupted" in stderr and len(stderr.strip().splitlines()) == 1
    while time.time() - stopped_at < 0.1:
        time.sleep(0.02)
    assert robot.power == {0: 0, 1: 0, 2: 0}, "the motors were stopped by the adapter (no watchdog runs)"
    summary = json.loads((tmp_path / "interrupted" / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert len(read_csv(str(tmp_path / "interrupted" / "result.csv"))) == summary["rows"] > 10


def test_a_fall_stops_the_motors(watched, tmp_path):
    robot = watched(phi0=0.35)
    results = cosim.run(LOADED, tmp_path, stop_time=3.5, progress=False,  # released at 2 s, down within 0.5 s
                        set_values=values(robot, **{"controller.phi_B_initial": 0.35}))
    assert results["controller.fallen"][-1] == 1
    assert results["controller.U"][-1] == 0.0
    assert robot.power == {0: 0, 1: 0, 2: 0}


def test_no_brick_is_one_clear_line(tmp_path):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        free_port = probe.getsockname()[1]
    result = subprocess.run([console_script("singletrack"), "run", str(SCENARIO), "-o", str(tmp_path),
                             "--set", f"robot.server_port={free_port}"], capture_output=True, text=True,
                            timeout=60, env={**os.environ})
    assert result.returncode == 1
    assert "no NXT brick found" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_usb_without_libusb_says_what_to_install(tmp_path, monkeypatch):
    """pyusb's NoBackendError (no libusb) is no nxt-python error; the run says what is missing.
    (The FMU runs in this interpreter: nxt-python is the one imported here.)"""
    import nxt.locator

    class NoBackendError(Exception):  # pyusb's, by name: pyusb is optional
        pass

    def no_libusb(**options):
        raise NoBackendError("No backend available")
    monkeypatch.setattr(nxt.locator, "find", no_libusb)
    with pytest.raises(cosim.RunError, match=r"robot: initialization failed: the USB backend finds no libusb "
                                             r"\(pyusb: No backend available\); install it \(Debian: apt install "
                                             r"libusb-1.0-0\) and pyusb"):
        cosim.run(SCENARIO, tmp_path, set_values={"robot.backend": "usb"}, progress=False)


def test_a_gyro_missing_from_its_port_is_one_clear_line_and_no_motor_runs(watched, tmp_path):
    robot = watched(phi0=0.0)  # the simulated brick has its gyro on port 1; port 3 is open
    with pytest.raises(cosim.RunError, match="no gyro on sensor port 3 .*reads 1023"):
        cosim.run(SCENARIO, tmp_path, stop_time=3.0, progress=False,
                  set_values=values(robot, **{"robot.gyro_port": 3}))
    assert robot.power == {0: 0, 1: 0, 2: 0} and not robot.released


@pytest.mark.parametrize("policy", ["warn", "skip", "abort"])
def test_the_overrun_policy_when_the_link_is_slower_than_the_step(watched, tmp_path, policy):
    # 40 ms per reply and two replies per cycle: every 50 ms step takes about 80 ms (the adapter
    # would refuse that at the start: told to run late, it leaves the overrun to the master)
    robot = watched(phi0=0.0, latency=0.04, jitter=0.0)
    scenario = {"include": SCENARIO, "experiment": {"stop": 2.0, "step": 0.05, "overrun": policy,
                                                    "max_missed_deadlines": 1.0}}

    def run(stop_time=None):
        return cosim.run(scenario, tmp_path / "out", progress=False, stop_time=stop_time,
                         set_values=values(robot, **{"robot.check_period": False}))
    if policy == "warn":  # by default, a run that misses more than 5 % of its deadlines fails
        scenario["experiment"].pop("max_missed_deadlines")
        with pytest.raises(cosim.RunError, match=r"\d+ of 20 macro steps missed their deadline, more than the 5 %") \
                as raised:
            run(stop_time=1.0)
        assert raised.value.exit_status == 3 and robot.power == {0: 0, 1: 0, 2: 0}
        scenario["experiment"]["max_missed_deadlines"] = 1.0
    if policy == "abort":
        with pytest.raises(cosim.RunError, match=r"macro step 1 \(t=0.05 s\) started \S+ ms late.*use a longer step"):
            run()
        return
    summary = run().summary
    figures, loop = summary["real_time"], summary["step_loop_time_s"]
    steps = figures["components"]["robot"]["step_time_median_ms"] / 1000.0
    assert steps > 0.07 and figures["missed_deadlines"] > 30
    if policy == "warn":  # late steps back to back: the loop waits for no slot (what the timer did, not
        # the scheduler: the loop's other time grows with the machine's load)
        assert figures["skipped_slots"] == 0 and figures["waited_s"] < 0.01 * loop
    else:  # each step waits for the next free slot: a regular 100 ms period, one slot given up per step
        assert 30 <= figures["skipped_slots"] <= 50
        slots = (40 + figures["skipped_slots"]) * 0.05  # a loaded machine adds its own lateness on top
        assert 0.9 * slots <= loop <= 1.25 * slots


# --- a brick that is not our twin: one telegram per read (as nxt-server), time per telegram --------

@pytest.fixture
def strict():
    """A StrictBrick in this process (for runs whose balance is not the question)."""
    sys.path.insert(0, str(STRICT_BRICK.parent))
    from strict_brick import StrictBrick
    made = []

    def make(**settings):
        made.append(StrictBrick(**settings).start())
        return made[-1]
    yield make
    for brick in made:
        brick.stop()


def strict_values(brick, **more):
    """The run's settings for a StrictBrick, which runs no program: no watchdog required."""
    return {"robot.server_port": brick.port, "robot.require_watchdog": False, **more}


def test_the_hil_scenario_balances_against_a_brick_that_takes_one_telegram_per_read(tmp_path):
    """10 ms per telegram, each read one telegram (a second one TCP joined to it is lost): the
    adapter finds the server does not split reads, sends every telegram answered, A and B in one
    command (the enhanced firmware's pair; all three ports while every power is 0), C never alone
    (its power stays 0): 3 telegrams a cycle."""
    counts = tmp_path / "counts.json"
    results, released = balance_against_a_brick_process(SCENARIO, tmp_path, strict_brick_process(0.010, "--counts",
                                                                                                  counts), watchdog=False)
    assert_balanced(released)
    handled = json.loads(counts.read_text())
    assert handled["joined"] == 1, "only the adapter's probe joined two telegrams; no request was lost"
    steps = results.summary["real_time"]["components"]["robot"]["steps"]
    wheels = handled["kinds"]["04:03"] + handled["kinds"]["04:ff"]  # all three ports while U and U_drive are 0
    assert wheels == steps + 5 + 1 + 2, "one wheel command a cycle (+ 5 timed cycles, the probe, start and stop)"
    assert set(handled["kinds"]) == {"04:03", "04:ff", "06", "07", "0b", "05", "0a", "0d", "03"}, "no A, B or C alone"
    assert handled["kinds"]["03"] == 3, "a beep at 3, 2 and 1 s before the end"
    assert handled["kinds"]["07"] == steps + 5, "one gyro read a cycle"
    start = 6 + 5 * 3  # probes (split reads, A+B), battery, gyro mode, tacho reset, all at 0; 5 timed cycles
    assert handled["telegrams"] == start + 3 * steps + steps // 25 + 3 + 1, \
        "3 telegrams a cycle, a battery read every 25, 3 beeps, one to stop"


def test_the_lego_firmware_gets_a_and_b_apart_and_c_only_when_it_changes(strict, tmp_path):
    brick = strict(per_telegram=0.004, enhanced=False)
    results = cosim.run(LOADED, tmp_path, stop_time=1.0, progress=False,
                        set_values=strict_values(brick, **{"robot.U_drive": 2.0}))
    kinds = brick.counts()["kinds"]
    steps = results.summary["real_time"]["components"]["robot"]["steps"]
    assert kinds["04:00"] == kinds["04:01"] == steps + 5, "A and B one command each (LEGO's has no A+B)"
    assert kinds["04:02"] == 1, "C once: its power never changed"
    assert kinds["04:03"] == 1, "the A+B probe, refused"
    assert brick.power() == {0: 0, 1: 0, 2: 0}, "stopped at the end: all three in one command"
    assert kinds["04:ff"] == 2, "at the start and at the end"
    beats = [args[4] for opcode, args in brick.telegrams if opcode == 0x04 and args[0] == 0]
    assert len(beats) == steps + 5 and all(1 <= beat <= 100 for beat in beats), "A's heartbeat, in its turn ratio"
    assert all(now != before for before, now in zip(beats, beats[1:])), "a new one every cycle"


def test_a_brick_too_slow_for_the_period_is_refused_at_the_start(strict, tmp_path):
    brick = strict(per_telegram=0.025)  # 3 telegrams: 75 ms, a 50 ms step leaves 40
    with pytest.raises(cosim.RunError) as refused:
        cosim.run(SCENARIO, tmp_path, stop_time=5.0, progress=False, set_values=strict_values(brick))
    message = str(refused.value)
    # at least the 75 ms the telegrams take; a loaded machine adds to it (measured 2026-12-25 at a
    # load of 9 on 2 cores: 78 to 88 ms), so no upper limit
    assert re.search(r"robot: .*a cycle's 3 telegrams take (7[5-9]|[89]\d|[1-9]\d\d+) ms on this link "
                     r"\(measured at the start\), more than the 40 ms a 0.05 s step leaves them; use a step of at "
                     r"least 0.\d+ s \(experiment.step\), a faster link, or robot.check_period=false to run late",
                     message), message
    assert "\n" not in message
    assert all(args[1] == 0 for opcode, args in brick.telegrams if opcode == 0x04), "no motor ever ran"
    assert brick.plant.release_time is None


def test_a_fast_brick_leaves_the_master_its_reserve(strict, tmp_path):
    """2 ms per telegram: the reads end a fifth of the step before its end, leaving the master
    that fifth to keep its deadlines, and the command follows its gyro reading by about that fifth."""
    brick = strict(per_telegram=0.002)
    results = cosim.run(LOADED, tmp_path, stop_time=3.0, progress=False, set_values=strict_values(brick))
    robot = results.summary["real_time"]["components"]["robot"]
    # the adapter's own timing, not the deadlines the machine's load makes the master miss (measured
    # 2026-12-25 at a load of 10 on 2 cores, four runs: 4 to 37 of 60 missed; the step's median 38.4
    # to 41.4 ms of 50, the command's delay 7.7 to 13.6 ms)
    assert 0.7 * 50 < robot["step_time_median_ms"] < 0.9 * 50
    assert 5 < robot["command_delay_median_ms"] < 25


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_motors_of_a_lock_step_brick(strict, tmp_path, stop_signal):
    brick = strict(per_telegram=0.005)
    command = [console_script("singletrack"), "run", str(scenario_file(tmp_path, LOADED)), "-o", str(tmp_path),
               "--stop-time", "20", "--set", f"robot.server_port={brick.port}", "--set", "robot.require_watchdog=false",
               "--set", "controller.calibration_time=1.0"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    started = wait_for(lambda: any(brick.power().values()) or process.poll() is not None, 30)
    assert started and process.poll() is None, f"the motors never started: {process.communicate()[1]}"
    os.killpg(process.pid, stop_signal)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130, stderr
    assert brick.power() == {0: 0, 1: 0, 2: 0}, "a brick without watchdog: the adapter stopped them"


# --- the on-brick watchdog (hil/watchdog.nxc) --------------------------------------------------------

def drive_constantly(folder, port, require_watchdog):
    """``singletrack run`` of the robot alone at a constant 3 V (power 37 every step: only the
    heartbeat changes) in its own process group."""
    scenario = scenario_file(folder, {"name": "drive", "components": {"robot": {
        "fmu": "NXTRobot", "parameters": {"server_port": port, "require_watchdog": require_watchdog},
        "start": {"U": 3.0}}}, "experiment": {"stop": 60.0, "step": 0.05}})
    return subprocess.Popen([console_script("singletrack"), "run", str(scenario), "-o", str(folder / "out"),
                             "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


@pytest.mark.parametrize("started", [True, False], ids=["watchdog", "none"])
def test_a_frozen_master_leaves_the_motors_stopped_by_the_watchdog(watched, tmp_path, started):
    """The master drives the simulated brick; SIGSTOP freezes it (the link goes silent, the
    socket stays open): with the watchdog uploaded and started (``singletrack hil watchdog``)
    the motors stop within its timeout and a margin, without it they keep their power."""
    robot = watched(phi0=0.0)
    if started:
        code, _, err = cli("hil", "watchdog", "--server-port", robot.twin.port)
        assert code == 0, err
    process = drive_constantly(tmp_path, robot.twin.port, started)
    try:
        assert wait_for(lambda: robot.power[0] == 37, 30), "the motors never started"
        time.sleep(0.5)  # driving: the watchdog sees the heartbeat and lets them run
        assert robot.power[0] == 37 and process.poll() is None
        os.killpg(process.pid, signal.SIGSTOP)
        stopped = wait_for(lambda: robot.power[0] == 0, TIMEOUT + 1.0)
        if started:
            assert stopped and robot.power == {0: 0, 1: 0, 2: 0}, "the watchdog stopped the motors"
        else:
            assert not stopped and robot.power == {0: 37, 1: 37, 2: 0}, "nothing else stops them"
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # frozen or not
        process.communicate(timeout=30)


def test_the_run_refuses_a_brick_without_the_watchdog(watched, tmp_path):
    robot = watched(phi0=0.0)
    with pytest.raises(cosim.RunError) as refused:
        cosim.run(SCENARIO, tmp_path, progress=False, set_values={"robot.server_port": robot.twin.port})
    message = str(refused.value)
    assert re.search(r"robot: initialization failed: the watchdog does not run on the brick \(the brick says: no "
                     r"active program\), so a lost link would leave the motors at their last power; start it with "
                     r"`singletrack hil watchdog` \(the connection options as for the run\), or set "
                     r"robot.require_watchdog=false to drive without it", message), message
    assert "\n" not in message
    assert robot.power == {0: 0, 1: 0, 2: 0} and not robot.twin.plant.touched, "no motor ran"
