"""Identification on our simulator's data with known parameters (thesis 3): ARX fit on
validation data, the grey box and its step validation, the centre of gravity from a free
swing, the motor's curves; bad data refused. A real robot's log, from an independent
generator, is tests/test_identification_real_log.py's."""

import json
import subprocess

import numpy as np
import pytest

import cosim
from helpers import console_script, cosim_root
from singletrack.identification import physical

SCENARIOS = cosim_root() / "scenarios"


def singletrack(*args):
    return subprocess.run([console_script("singletrack"), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


@pytest.fixture(scope="module")
def hanging(tmp_path_factory):
    """The identification experiment of thesis 3.4: hanging robot, PRBS voltage, sensor noise on."""
    folder = tmp_path_factory.mktemp("hanging")
    return cosim.run(SCENARIOS / "identification_hanging.yaml", folder, progress=False).csv


@pytest.fixture(scope="module")
def exact_record(tmp_path_factory):
    """An exact ARX(2,2,1) record as a CSV, at 17 digits."""
    u = np.sign(np.random.RandomState(1).standard_normal(2000))
    y = np.zeros_like(u)
    for k in range(2, len(u)):
        y[k] = 1.5 * y[k - 1] - 0.7 * y[k - 2] + 0.5 * u[k - 1] + 0.25 * u[k - 2]
    data = tmp_path_factory.mktemp("exact") / "exact.csv"
    np.savetxt(data, np.column_stack([0.01 * np.arange(len(u)), u, y]), delimiter=",", header="time,u,y",
               comments="", fmt="%.17g")
    return data


def identify_exact(record, folder, *options):
    result = singletrack("identify", record, "--model", "arx", "--input", "u", "--output-column", "y", "-o", folder,
                         *options)
    assert result.returncode == 0, result.stderr
    assert "the data look noise-free" in result.stdout
    return json.loads((folder / "arx.json").read_text())


def test_identify_on_noise_free_data_chooses_the_true_orders_and_says_so(exact_record, tmp_path):
    """Every larger structure fits the record to round-off too: the report names the smallest."""
    report = identify_exact(exact_record, tmp_path, "--offset")
    assert (report["na"], report["nb"], report["nk"]) == (2, 2, 1) and report["chosen_by"] == "mdl"
    np.testing.assert_allclose(report["a"] + report["b"], [-1.5, 0.7, 0.5, 0.25], atol=1e-9)
    assert report["noise_free"] and report["relative_loss"] < 1e-25 and report["fit_simulated_percent"] > 99.999


def test_detrended_exact_data_without_the_offset_need_an_integrator(exact_record, tmp_path):
    """Detrending by the means leaves the operating point's constant in the equation; without
    --offset the smallest exact structure absorbs it by a common factor (1 - q^-1) in A and B."""
    report = identify_exact(exact_record, tmp_path)
    assert (report["na"], report["nb"], report["nk"]) == (3, 3, 1) and report["c"] is None
    quotient, remainder = np.polydiv([1.0, *report["a"]], [1.0, -1.0])
    np.testing.assert_allclose(quotient, [1.0, -1.5, 0.7], atol=1e-9)
    np.testing.assert_allclose(remainder, 0.0, atol=1e-9)


# measured 96.6, 81.0 and 66.0 % (the motor's driver drop is a nonlinearity ARX cannot follow)
@pytest.mark.parametrize("output, least_fit", [("body.omega_W", 95.0), ("gyro.counts", 70.0),
                                               ("encoder.count", 60.0)])
def test_arx_fits_the_hanging_robot_on_validation_data(hanging, tmp_path, output, least_fit):
    result = singletrack("identify", hanging, "--model", "arx", "--input", "motor.U", "--output-column", output,
                         "--every", 10, "-o", tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "arx.json").read_text())
    assert report["fit_simulated_percent"] > least_fit
    assert report["fit_one_step_percent"] > 95.0
    assert (tmp_path / "arx_validation.png").stat().st_size > 5000


def test_centre_of_gravity_from_a_free_swing(tmp_path):
    """True l = 0.109 m. The physical pendulum recovers it within 1 mm from the noisy gyro;
    eq. 37's point-mass formula gives J_B / (m l) = 0.175 m, because Table 4's J_B = 0.04 kg m2 is
    not m l^2 = 0.025 kg m2 (see the README)."""
    data = cosim.run(SCENARIOS / "pendulum_swing.yaml", tmp_path / "run", progress=False).data
    fit = physical.swing(data["time"], data["gyro.counts"])
    point_mass, pendulum = physical.centre_of_gravity(fit["period"], 9.8067, 0.04, 2.1)
    assert pendulum == pytest.approx(0.109, abs=1e-3)
    assert point_mass == pytest.approx(0.04 / (2.1 * 0.109), abs=2e-3)


def test_motor_curves_from_noisy_measurements(tmp_path):
    rng = np.random.default_rng(7)
    torque = np.linspace(0.02, 0.34, 30)
    voltage = 48.6606 * torque ** 3 + 18.6752 * torque + rng.normal(0, 0.05, torque.size)
    fit = physical.stall_curve(torque, voltage)
    # measured 2026-12-25 over seeds 0..1999: the errors at most 3.8 (c3) and 4.2 (c1) standard errors,
    # those at most 4.2 % and 0.85 % of the values (seed 7's c1 was 0.88 % off: a 1 % bound failed 9 % of seeds)
    for name, truth, most in (("c3", 48.6606, 0.05), ("c1", 18.6752, 0.01)):
        assert abs(fit[name].value - truth) < 5 * fit[name].standard_error < 5 * most * truth, name
    volts = np.linspace(1, 8, 15)
    speed = 1.7793 * volts - 0.1545 + rng.normal(0, 0.02, volts.size)
    path = tmp_path / "no_load.csv"
    path.write_text("U,omega\n" + "\n".join(f"{a},{b}" for a, b in zip(volts, speed)) + "\n")
    result = singletrack("identify", path, "--model", "motor-no-load", "--input", "U", "--output-column", "omega",
                         "--component", "motor", "-o", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    import yaml
    parameters = yaml.safe_load((tmp_path / "out" / "parameters.yaml").read_text())["components"]["motor"]["parameters"]
    # over the same seeds s1 at most 0.44 % off, s0 at most 0.040 (its standard error about 0.012)
    assert parameters["s1"] == pytest.approx(1.7793, rel=0.01) and parameters["s0"] == pytest.approx(0.1545, abs=0.05)


def write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, options, message", [
    ("time,u,y\n0,1,0\n0.01,0,1\n0.02,1,0\n", ["--orders", "2,2,1"], "too few for na=2"),
    ("time,u,y\n" + "".join(f"{k * 0.01},1,{k}\n" for k in range(100)), ["--orders", "1,1,1"], "the input is constant"),
    ("time,u\n0,1\n0.01,2\n", [], "no column 'y'"),
    ("time,u,y\n0,1,0\n0.01,nan,1\n0.02,1,0\n", [], "NaN or Inf at row 3"),
    ("time,u,y\n" + "".join(f"{t},{k % 2},{k}\n" for k, t in enumerate([0, 0.01, 0.02, 0.05, 0.06] * 1)),
     [], "not uniform"),
])
def test_bad_data_is_refused_in_one_line(tmp_path, text, options, message):
    result = singletrack("identify", write(tmp_path, text), "--model", "arx", "--input", "u", "--output-column", "y",
                         *options, "-o", tmp_path / "out")
    assert result.returncode == 1
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr, result.stderr


def test_grey_box_fit_and_step_validation(tmp_path):
    """Output-error fit of the co-simulated body and motor to the first 4 s of the hanging
    experiment's gyro and tacho counts, from 20 % off the defaults; then the fitted model on
    the 8 V step (Fig. 19). k_W (2e-5) is below what the data can see, so it keeps its given
    value and says so."""
    hanging = cosim.run(SCENARIOS / "identification_hanging.yaml", tmp_path / "hanging", stop_time=4.0,
                        progress=False).csv
    step = cosim.run(SCENARIOS / "step_validation.yaml", tmp_path / "step", progress=False).csv
    result = singletrack("identify", hanging, "--model", "greybox", "--input", "motor.U", "--every", 10,
                         "--set", "J_B=0.048", "--set", "k_B=0.32", "--set", "l_1=0.13",
                         "--validation", step, "-o", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    import re
    import yaml
    values = yaml.safe_load((tmp_path / "out" / "parameters.yaml").read_text())["components"]["body"]["parameters"]
    assert values["J_B"] == pytest.approx(0.0400, rel=0.05)
    assert values["J_W"] == pytest.approx(0.0092, rel=0.05)
    assert values["k_B"] == pytest.approx(0.4000, rel=0.05)
    assert values["l_1"] == pytest.approx(0.109, rel=0.05)
    assert "k_W" not in values and "kept at the given value: k_W" in result.stdout, result.stdout
    fits = [float(f) for f in re.findall(r"fit (-?[0-9.]+) % \(lean rate\), (-?[0-9.]+) %", result.stdout)[0]]
    assert fits[0] > 80.0 and fits[1] > 95.0, result.stdout  # the fall's end, 1 ms apart, costs the rate 10 %
    assert (tmp_path / "out" / "step_validation.png").stat().st_size > 5000


def test_grey_box_jacobian_in_a_helper_process_gives_the_same_fit(hanging):
    """The Jacobian's columns shared with a helper process: the same fit, bit for bit, with
    the same number of co-simulations."""
    from fmpy.util import read_csv
    from singletrack.identification.greybox import Experiment, defaults, fit
    data = read_csv(str(hanging))[:2000:20]  # 2 s at 20 ms: a fast fit
    start = {**defaults(), "J_B": 0.045}
    results = []
    for helpers in (0, 1):
        with Experiment(data["time"], data["motor.U"], data["gyro.counts"], data["encoder.count"]) as experiment:
            results.append(fit(experiment, start, helpers=helpers))
    alone, shared = results
    assert alone.values == shared.values and alone.evaluations == shared.evaluations > 10
    assert alone.fixed == shared.fixed and alone.values != start, "the fit moved"
