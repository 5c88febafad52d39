"""SSP 1.0 exchange: export validates against the schema, a package runs as a scenario with the
original's results, and fmpy's own SSP simulator agrees with our master."""

import math
import os
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd

import cosim
from fmus.robot import MOTOR
from helpers import console_script, cosim_root
from cosim.scenario import ScenarioError
from cosim.ssp import export_ssp
from crosstool import ecos_csv, ecos_program, fmpy_parameter_set

pytestmark = pytest.mark.crosstool

SCENARIOS = cosim_root() / "scenarios"


def test_export_validates_and_round_trips(tmp_path):
    package = export_ssp(SCENARIOS / "identification_hanging.yaml", tmp_path / "system.ssp")
    ssd = read_ssd(str(package), validate=True)
    assert [e.name for e in ssd.system.elements] == ["motor", "body", "gyro", "encoder"]
    transformed = [c for c in ssd.system.connections if c.startConnector == "i"]
    assert len(ssd.system.connections) == 5 and transformed
    with zipfile.ZipFile(package) as archive:
        assert "resources/body.fmu" in archive.namelist() and "resources/body.ssv" in archive.namelist()
        assert b"<ssc:LinearTransformation factor=\"2.0\"" in archive.read("SystemStructure.ssd")
    original = cosim.run(SCENARIOS / "identification_hanging.yaml", tmp_path / "a", progress=False,
                         stop_time=2.0).data
    imported = cosim.run(package, tmp_path / "b", progress=False, stop_time=2.0).data
    for column in ("body.phi_B", "body.omega_W", "gyro.counts", "encoder.count"):
        np.testing.assert_array_equal(imported[column], original[column])


def test_fmpy_ssp_agrees_with_our_master(tmp_path):
    """fmpy.ssp steps every FMU, then copies outputs to inputs, and labels a step's row with its
    start time: its rows are ours one step later. It ignores the SSD's parameter bindings, so
    the package's parameter sets are passed to it (crosstool.fmpy_parameter_set)."""
    package = export_ssp(SCENARIOS / "pendulum_swing.yaml", tmp_path / "swing.ssp")
    theirs = simulate_ssp(str(package), stop_time=1.0, step_size=1e-3, parameter_set=fmpy_parameter_set(package))
    ours = cosim.run(package, tmp_path / "ours", progress=False, stop_time=1.0, algorithm="jacobi").data
    n = len(theirs)
    np.testing.assert_allclose(theirs["body.phi_B"], ours["body.phi_B"][1:n + 1], rtol=0, atol=1e-12)
    assert np.array_equal(theirs["gyro.counts"], ours["gyro.counts"][1:n + 1])


def test_a_broken_package_is_refused(tmp_path):
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as archive:
        archive.writestr("SystemStructure.ssd", "<ssd:SystemStructureDescription xmlns:ssd="
                                                "'http://ssp-standard.org/SSP1/SystemStructureDescription'/>")
    with pytest.raises(ScenarioError, match="does not follow the SSP 1.0 schema"):
        cosim.run(bad, tmp_path / "out")
    (tmp_path / "not.ssp").write_text("plain text")
    result = subprocess.run([console_script("singletrack"), "run", str(tmp_path / "not.ssp")], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 1 and "not an SSP package" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("damage, message", [
    (lambda text: text.replace('value="0.0"', 'value="abc"', 1),
     r"bad.ssp: resources/body.ssv does not follow the SSP 1.0 schema: ERROR \(line \d+, column \d+\): "
     r"Element 'ssv:Real', attribute 'value': 'abc' is not a valid value"),
    (lambda text: text.replace("<ssv:Parameters>", "<ssv:Parameters><bogus", 1),
     r"bad.ssp: resources/body.ssv is not well-formed XML: "),
], ids=["a value of the wrong type", "not XML"])
def test_a_broken_parameter_file_is_named_with_its_reason(tmp_path, damage, message):
    package = export_ssp(SCENARIOS / "identification_hanging.yaml", tmp_path / "system.ssp")
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(package) as source, zipfile.ZipFile(bad, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            target.writestr(item, damage(data.decode()).encode() if item.filename == "resources/body.ssv" else data)
    with pytest.raises(ScenarioError, match=message) as raised:
        cosim.run(bad, tmp_path / "out")
    assert "\n" not in str(raised.value)


def test_ecos_runs_our_package_like_our_master(tmp_path):
    """ecos (ecospy), an independent C++ engine, loads the package, hosts our pythonfmu FMUs and
    initialises them from the component-bound parameter sets named 'initial'."""
    from ecospy import EcosSimulation
    package = export_ssp(SCENARIOS / "pendulum_swing.yaml", tmp_path / "swing.ssp")
    ours = cosim.run(package, tmp_path / "ours", progress=False, stop_time=1.0, algorithm="jacobi").data
    angles = []
    with EcosSimulation(ssp_path=str(package), step_size=1e-3) as simulation:
        assert simulation.init(parameter_set="initial")
        for _ in range(1000):
            simulation.step()
            angles.append(simulation.get_real("body::phi_B"))
        simulation.terminate()
    np.testing.assert_allclose(angles, ours["body.phi_B"][1:1001], rtol=0, atol=1e-12)


def test_ecos_s_command_line_program_runs_our_fmus_with_no_python_in_the_process(tmp_path, fmu_dir):
    """Our FMUs' binary loads libpython itself (fmus/binary.py): the process is ecos's own, no
    LD_PRELOAD. The bare DCMotor FMU and the pendulum package agree with our master."""
    ecos = ecos_program(tmp_path)
    environment = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    motor = subprocess.run([ecos, "simulate", "--path", str(fmu_dir / "DCMotor.fmu"), "--stopTime", "0.1",
                            "--stepSize", "0.01"], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                           env=environment)
    assert motor.returncode == 0, motor.stdout[-500:] + motor.stderr[-500:]
    theirs = ecos_csv(tmp_path / "DCMotor.csv")
    ours = cosim.run({"components": {"motor": {"fmu": str(fmu_dir / "DCMotor.fmu")}},
                      "experiment": {"stop": 0.1, "step": 0.01}}).data
    for name in ("tau", "i", "U_applied"):
        np.testing.assert_array_equal(theirs[f"instance::{name}"], ours[f"motor.{name}"], err_msg=name)
    assert np.allclose(theirs["instance::R"], MOTOR["R"], rtol=0, atol=1e-6), "the FMU's own parameters, as it reports them"
    package = export_ssp(SCENARIOS / "pendulum_swing.yaml", tmp_path / "swing.ssp")
    swing = subprocess.run([ecos, "simulate", "--path", str(package), "--stopTime", "1", "--stepSize", "0.001",
                            "--parameterSet", "initial"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                           env=environment)
    assert swing.returncode == 0, swing.stdout[-500:] + swing.stderr[-500:]
    logged = ecos_csv(tmp_path / "swing.csv")
    lean = logged["body::phi_B"]
    ours = cosim.run(package, progress=False, stop_time=1.0, algorithm="jacobi").data
    n = len(lean)  # ecos logs the points it steps from: the last one, at the stop, is not among them
    assert n >= 999 and np.allclose(logged["time"], ours["time"][:n], rtol=0, atol=5e-7)
    np.testing.assert_allclose(lean, ours["body.phi_B"][:n], rtol=0, atol=5e-7)  # ecos writes six decimals
    assert np.ptp(lean) > 0.1, "the pendulum swings (from 0.1 rad off hanging)"


@pytest.mark.parametrize("name", ["ReactionWheelBody", "DCMotor", "GyroSensor", "PlanarKinematics"])
def test_our_fmus_run_standalone_in_ecos(fmu_dir, name):
    from ecospy import EcosSimulation, EcosSimulationStructure
    structure = EcosSimulationStructure()
    structure.add_model("unit", str(fmu_dir / f"{name}.fmu"))
    start = {"ReactionWheelBody": {"unit::phi_B": 0.05}, "DCMotor": {"unit::U": 6.0},
             "GyroSensor": {"unit::noise_std": 0.0, "unit::bias_random_walk": 0.0},
             "PlanarKinematics": {"unit::v_cmd": 1.0, "unit::alpha": 0.1, "unit::alpha_cmd": 0.1}}[name]
    structure.add_parameter_set("initial", start)
    with EcosSimulation(structure=structure, step_size=1e-3) as simulation:
        assert simulation.init(parameter_set="initial")
        simulation.step(200)
        probe = {"ReactionWheelBody": ("unit::phi_B", lambda v: v > 0.05),
                 "DCMotor": ("unit::tau", lambda v: 48.6606 * v ** 3 + 18.6752 * v == pytest.approx(6.0)),  # eq. 43
                 "GyroSensor": ("unit::offset_actual", lambda v: v == 595.0),
                 "PlanarKinematics": ("unit::theta", lambda v: v == pytest.approx(0.2 * math.tan(0.1) / 0.25))}[name]
        assert probe[1](simulation.get_real(probe[0]))
        simulation.terminate()
