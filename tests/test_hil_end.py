"""The end of a HIL run and a robot owner's set-up (issue 16, item 4): the end said ahead on
the console and by the brick (nxt-python's play_tone, which the simulated brick keeps), the
choice of a run until Ctrl-C (no stop time: the log streams to disk and is kept, the motors
stop), and the udev rule the package ships."""

import json
import os
import re
import signal
import subprocess
import tomllib

import pytest
from fmpy.util import read_csv

import cosim
from helpers import cli, console_script, cosim_root, on_a_loaded_machine, scenario_file, wait_for, write_scenario
from hil.nxt_robot import BEEP
from hil.twin import Twin, TwinSettings

SCENARIO = cosim_root() / "scenarios" / "hil_balance.yaml"
RULES = cosim_root() / "hil" / "70-lego-nxt.rules"


@pytest.fixture
def twin():
    """A simulated brick with the on-brick watchdog started, in this process."""
    made = Twin(TwinSettings(port=0, latency=0.005, jitter=0.001)).start()
    code, _, err = cli("hil", "watchdog", "--server-port", made.port)
    assert code == 0, err
    yield made
    made.stop()


def motors_stopped(brick) -> bool:
    with brick.plant.lock:
        return brick.plant.power == {0: 0, 1: 0, 2: 0}


@pytest.mark.realtime
def test_a_run_with_a_stop_time_says_at_the_start_and_three_seconds_ahead_that_the_robot_falls(twin, tmp_path):
    scenario = scenario_file(tmp_path, on_a_loaded_machine(SCENARIO))
    code, out, err = cli("run", scenario, "-o", tmp_path / "out", "--no-plots", "--stop-time", 3,
                         "--set", f"robot.server_port={twin.port}", "--set", "controller.calibration_time=1")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == ("robot: the run ends at t=3 s: the motors stop then, and a balancing robot falls: catch it "
                        "(the brick beeps the last 3 s; `singletrack run --until-interrupted` goes on until Ctrl-C)")
    assert lines[1] == "robot: t=0 s: the run ends in 3 s: the motors stop then, and a balancing robot falls: catch it"
    assert lines[2].startswith("61 rows in "), out
    assert [tone[1:] for tone in twin.tones] == [BEEP] * 3, "a beep at 3, 2 and 1 s left"
    assert motors_stopped(twin)


@pytest.mark.realtime
def test_a_run_until_interrupted_balances_streams_its_log_and_stops_the_motors_at_ctrl_c(twin, tmp_path):
    scenario = scenario_file(tmp_path, on_a_loaded_machine(SCENARIO))
    command = [console_script("singletrack"), "run", str(scenario), "-o", str(tmp_path), "--no-plots",
               "--until-interrupted", "--set", f"robot.server_port={twin.port}",
               "--set", "controller.calibration_time=1"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        streamed = tmp_path / ".partial" / "result.csv"
        assert wait_for(lambda: streamed.is_file() and len(streamed.read_text().splitlines()) > 20, 60), \
            "the log reaches the disk as the run goes (a block a second: 20 rows)"
        assert wait_for(lambda: not motors_stopped(twin), 30), "the motors never started"
        os.killpg(process.pid, signal.SIGINT)  # to the process group, as a terminal's Ctrl-C
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 130, err
    assert re.fullmatch(r"singletrack: interrupted at t=\S+ s \(the \d+ rows up to t=\S+ s are kept in "
                        + re.escape(str(tmp_path / "interrupted")) + r"\)\n", err), err
    assert out.startswith("robot: the run has no stop time: it goes on until Ctrl-C or SIGTERM"), out
    assert motors_stopped(twin), "the adapter stopped the motors"
    assert twin.tones == [], "no end to count down to"
    summary = json.loads((tmp_path / "interrupted" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stop"] is None
    rows = read_csv(str(tmp_path / "interrupted" / "result.csv"))
    assert len(rows) == summary["rows"] > 20 and rows["time"][-1] > 1.0


def test_a_simulation_until_interrupted_is_refused_in_one_line(tmp_path):
    code, _, err = cli("run", cosim_root() / "scenarios" / "balance_from_5deg.yaml", "-o", tmp_path,
                       "--until-interrupted")
    assert code == 1 and err.count("\n") == 1, err
    assert "balance_from_5deg.yaml: no stop time (experiment.stop .inf, --until-interrupted) is for a run with " \
           "hardware" in err
    code, _, err = cli("run", SCENARIO, "-o", tmp_path, "--until-interrupted", "--stop-time", 5)
    assert (code, err) == (1, "singletrack: a stop time (5 s) and until_interrupted: give one of them\n")


def test_a_stop_time_of_inf_is_none(tmp_path):
    """``experiment.stop: .inf`` (Simulink's inf) is a run until interrupted, as the flag is."""
    hardware = write_scenario(tmp_path, f"include: {SCENARIO}\nexperiment: {{stop: .inf}}\n", "hil.yaml")
    with cosim.prepare(hardware) as prepared:
        assert prepared.system.scenario.until_interrupted
    with cosim.prepare(hardware, stop_time=5.0) as prepared:  # --stop-time over the file's
        assert not prepared.system.scenario.until_interrupted and prepared.system.scenario.steps == 100
    simulation = write_scenario(tmp_path, f"include: {cosim_root() / 'scenarios' / 'balance_from_5deg.yaml'}\n"
                                          f"experiment: {{stop: .inf}}\n", "simulation.yaml")
    code, _, err = cli("run", simulation, "-o", tmp_path / "out")
    assert code == 1 and err.startswith(f"singletrack: {simulation}: no stop time") and err.count("\n") == 1, err


def test_the_udev_rule_shipped_is_the_one_the_readme_installs():
    """The rule the README shows is the file's; `hil udev` prints the file; the package data
    lists it (the wheel smoke, .ci/wheel-smoke, prints it from the installed wheel)."""
    rule = [line for line in RULES.read_text().splitlines() if line and not line.startswith("#")]
    assert rule == ['SUBSYSTEM=="usb", ATTRS{idVendor}=="0694", ATTRS{idProduct}=="0002", MODE="0660", '
                    'GROUP="plugdev", TAG+="uaccess"']
    readme = (cosim_root() / "README.md").read_text()
    assert rule[0] in readme
    for line in RULES.read_text().splitlines():
        if line.startswith("#   "):  # the install commands, in the README as in the file
            assert line[4:] in readme, line
    assert cli("hil", "udev") == (0, RULES.read_text(), "")
    package_data = tomllib.loads((cosim_root() / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert RULES.name in package_data["hil"]
    assert "hil udev" in (cosim_root() / ".ci" / "wheel-smoke").read_text()
