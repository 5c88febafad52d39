"""Identification on a real robot's log, as an independent generator (tests/hanging_robot.py,
scipy at rtol 1e-10, not our FMUs) writes it: body and motors 20 % off our defaults, the
motors with inductance, a gyro with its own offset, noise, drift and battery sag on |i|, a
tacho from 0. The motor is given from its own identification (the stall and no-load
curves), the masses as weighed."""

import re
import subprocess

import numpy as np
import pytest
import yaml

from hanging_robot import hanging_log, motor_curves, true_body, true_motor
from helpers import console_script
from singletrack.identification import greybox, physical

SEEDS = range(6)
CHECKED = ("J_B", "k_B", "l_1")  # what the issue asks to be recovered; J_W is checked too
DURATION = 2.0  # s of log at 10 ms: small data, a fast fit (about 2 s)


def singletrack(*args):
    return subprocess.run([console_script("singletrack"), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def motor_from_its_curves(seed=0) -> dict:
    """k_e, k_t, R as the motor's own identification gives them (L stays our model's)."""
    volts, stall, no_load = motor_curves(true_motor(), seed)
    no_load_curve, stall_curve = physical.no_load_speed(volts, no_load), physical.stall_curve(stall, volts)
    curves = {"c1": stall_curve["c1"].value, "c3": stall_curve["c3"].value,
              "s1": no_load_curve["s1"].value, "s0": no_load_curve["s0"].value}
    return physical.motor_from_curves(curves, greybox.defaults())


def start_values() -> dict:
    body = true_body()
    return {**greybox.defaults(), **motor_from_its_curves(), "m_B": body["m_B"], "m_W": body["m_W"]}


def test_the_motor_curves_give_the_dc_motor():
    truth, motor = true_motor(), motor_from_its_curves()
    for name in ("k_e", "k_t", "R", "c3"):
        # the stall curve's linear and cubic terms share its noise: R (from c1) within 3 %
        assert motor[name] == pytest.approx(truth[name], rel={"R": 0.03, "c3": 0.1}.get(name, 0.01)), name


def test_intervals_cover_the_truth_and_every_n_does_not_bias():
    """Six logs, six fits: each estimate within 5 %, and the 95 % intervals around the truth in at
    least 20 of the 24, each parameter's in at least 4 of 6 seeds. The fit of every second sample
    of the first log agrees with the full one within two standard errors (the co-simulation's
    step does not follow the data's)."""
    truth = true_body()
    start = start_values()
    covered = dict.fromkeys((*CHECKED, "J_W"), 0)
    results = []
    for seed in SEEDS:
        log = hanging_log(seed, duration=DURATION)
        with greybox.Experiment(log.time, log.voltage, log.gyro, log.tacho) as experiment:
            result = greybox.fit(experiment, start)
        results.append(result)
        for name in covered:
            assert result.values[name] == pytest.approx(truth[name], rel=0.05), (seed, name)
            low, high = result.intervals[name]
            covered[name] += low <= truth[name] <= high
        assert result.fixed == ["k_W"], "k_W is below what the data show"
    # a parameter's 95 % interval misses twice in 6 seeds by chance 3 % of the time (12 % for one of
    # the four: a new draw of the logs would fail "5 of 6"); measured 2026-12-25 over seeds 0..15: 61
    # of 64 covered, no parameter missed twice in a run of 6 seeds
    assert sum(covered.values()) >= 20 and min(covered.values()) >= len(SEEDS) - 2, covered
    log = hanging_log(SEEDS[0], duration=DURATION)
    with greybox.Experiment(log.time[::2], log.voltage[::2], log.gyro[::2], log.tacho[::2]) as experiment:
        halved = greybox.fit(experiment, start)
    for name in CHECKED:
        assert abs(halved.values[name] - results[0].values[name]) < 2 * halved.standard_errors[name], name


@pytest.fixture(scope="module")
def motor_files(tmp_path_factory):
    """The motor's parameter files from its own identification, by the command."""
    folder = tmp_path_factory.mktemp("motor")
    volts, stall, no_load = motor_curves(true_motor(), 0)
    np.savetxt(folder / "stall.csv", np.column_stack([stall, volts]), delimiter=",", header="tau,U", comments="")
    np.savetxt(folder / "no_load.csv", np.column_stack([volts, no_load]), delimiter=",", header="U,omega",
               comments="")
    files = []
    for model, data, columns in (("motor-stall", "stall.csv", ("tau", "U")),
                                 ("motor-no-load", "no_load.csv", ("U", "omega"))):
        result = singletrack("identify", folder / data, "--model", model, "--input", columns[0], "--output-column",
                             columns[1], "--component", "motor", "-o", folder / model)
        assert result.returncode == 0, result.stderr
        files.append(folder / model / "parameters.yaml")
    return files


def test_grey_box_command_on_a_real_log(tmp_path, motor_files):
    """The command end to end: the parameter file holds the body within 5 %, the gyro's offset
    and battery sag; the report the intervals, the fit, the residual analysis."""
    log = hanging_log(3, duration=DURATION)
    body = true_body()
    result = singletrack("identify", log.csv(tmp_path / "log.csv"), "--model", "greybox", "--input", "U",
                         "--gyro", "gyro", "--tacho", "tacho", *sum((["--parameters", f] for f in motor_files), []),
                         "--set", f"m_B={body['m_B']}", "--set", f"m_W={body['m_W']}", "-o", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    written = yaml.safe_load((tmp_path / "out" / "parameters.yaml").read_text())["components"]
    for name in CHECKED:
        assert written["body"]["parameters"][name] == pytest.approx(body[name], rel=0.05), name
    gyro = written["gyro"]["parameters"]
    assert gyro["offset"] == pytest.approx(601.3, abs=1.5) and gyro["load_sensitivity"] == pytest.approx(-3.0, abs=1.0)
    given_R = float(re.search(r"given: .*\bR = ([0-9.]+)", result.stdout)[1])
    assert given_R == pytest.approx(true_motor()["R"], rel=0.03), "the motor from its curves"
    row = re.search(r"\| l_1 \| ([0-9.]+) \| ([0-9.e-]+) \| ([0-9.]+) \.\. ([0-9.]+) \|", result.stdout)
    assert row and float(row[3]) < float(row[1]) < float(row[4]), result.stdout
    fits = [float(f) for f in re.findall(r"(?:lean rate|wheel angle to body) ([0-9.]+) %", result.stdout)]
    assert len(fits) == 2 and min(fits) > 90.0, result.stdout
    assert "residuals outside the 99 % band" in result.stdout
    assert (tmp_path / "out" / "greybox_resid.png").stat().st_size > 5000


def test_confounded_parameters_are_refused(tmp_path):
    """The hanging robot shows the masses and l_1 only as (m_B + m_W) l_1: fitting both is refused."""
    log = hanging_log(1, duration=2.0)
    result = singletrack("identify", log.csv(tmp_path / "log.csv"), "--model", "greybox", "--input", "U",
                         "--gyro", "gyro", "--tacho", "tacho", "--fit", "J_B,l_1,m_B", "-o", tmp_path / "out")
    assert result.returncode == 1
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "l_1 and m_B cannot be told apart" in result.stderr, result.stderr


@pytest.mark.parametrize("text, message", [
    ("components: {motor: {parameters: {s1: -2}}}", "s1 = -2: give a number > 0"),
    ("just: text", "no 'components' mapping"),
    ("components: {body: {parameters: {colour: 3}}}", "none of the model's parameters"),
    ("components: [", "not YAML"),
])
def test_bad_parameter_files_are_refused_in_one_line(tmp_path, text, message):
    (tmp_path / "given.yaml").write_text(text)
    log = hanging_log(1, duration=1.0)
    result = singletrack("identify", log.csv(tmp_path / "log.csv"), "--model", "greybox", "--input", "U",
                         "--gyro", "gyro", "--tacho", "tacho", "--parameters", tmp_path / "given.yaml",
                         "-o", tmp_path / "out")
    assert result.returncode == 1
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr, result.stderr
