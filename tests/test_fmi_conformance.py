"""Every FMU validates clean in fmpy and fmutool, declares units, descriptions and output
dependencies, runs standalone with `fmpy simulate`, and loads many times in one process."""

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pythonfmu
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from helpers import console_script, run
from cosim.slave import FmuError, FmuSlave
from fmus import FMU_NAMES

FEEDTHROUGH = {  # output -> inputs it depends on directly
    "DCMotor": {"tau": {"U", "omega"}, "i": {"U", "omega"}, "U_applied": {"U"}},
    "ReactionWheelBody": {},
    "GyroGimbal": {"omega_G": {"omega_G_cmd"}, "tau_lean": {"omega_G_cmd"}},
    "PlanarKinematics": {"alpha_dot": {"alpha_cmd"}, "v": {"v_cmd"}, "yaw_rate": {"v_cmd"}},
    "GyroSensor": {},
    "Encoder": {"count": {"phi"}, "angle": {"phi"}},
    "BalanceController": {name: {"gyro_counts", "encoder_count", "sample_interval", "command_delay"} for name in
                          ("U", "tau_cmd", "omega_B_hat", "phi_B_hat", "omega_W_hat", "bias_hat", "disturbance_hat",
                           "calibrating", "fallen")},
    "StateFeedback": {name: {"omega_B", "phi_B", "omega_W", "alpha", "phi_B_ref"} for name in ("tau", "U")},
    "GimbalFeedback": {"omega_G_cmd": {"omega_B", "phi_B", "phi_G"}},
    "SteeringController": {"alpha_cmd": {"x", "y", "theta", "v", "heading_ref"},
                           "heading_error": {"x", "y", "theta", "v", "heading_ref"},
                           "radius_error": {"x", "y"}, "phi_B_ref": {"v", "alpha"}},
    "NXTRobot": {},
}


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmpy_validate_finds_no_problem(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmutool_check_finds_no_problem(fmu_dir, name):
    result = subprocess.run([console_script("fmutool"), "-input", str(fmu_dir / f"{name}.fmu"), "-check"],
                            capture_output=True, text=True, timeout=120)
    text = result.stdout + result.stderr
    assert result.returncode == 0, text
    assert "compliant with FMI-2.0" in text and "No semantic error" in text, text
    assert "ERROR" not in text.upper().replace("NO SEMANTIC ERROR", ""), text


@pytest.mark.parametrize("name", FMU_NAMES)
def test_units_descriptions_and_dependencies(fmu_dir, name):
    model = read_model_description(fmu_dir / f"{name}.fmu")
    for variable in model.modelVariables:
        assert variable.description, f"{variable.name} has no description"
        if variable.type == "Real":
            assert variable.unit, f"{variable.name} has no unit"
            if variable.unit != "1":  # tools match and show variables by their quantity
                assert variable.declaredType and variable.declaredType.quantity, f"{variable.name} has no quantity"
                assert variable.declaredType.unit == variable.unit, variable.name
    declared = {unknown.variable.name: {v.name for v in unknown.dependencies}
                for unknown in model.outputs}
    outputs = {v.name for v in model.modelVariables if v.causality == "output"}
    assert set(declared) == outputs
    assert declared == {o: FEEDTHROUGH[name].get(o, set()) for o in outputs}
    assert model.coSimulation.canGetAndSetFMUstate == (name != "NXTRobot"), "hardware cannot roll back"
    from importlib.metadata import version
    assert model.version == version("singletrack") and "MIT" in model.copyright and model.license == "MIT"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_runs_standalone_with_fmpy_simulate(fmu_dir, tmp_path, name):
    """Every FMU runs in `fmpy simulate`; the NXTRobot against the simulated brick."""
    csv = tmp_path / "out.csv"
    command = [console_script("fmpy"), "simulate", str(fmu_dir / f"{name}.fmu"), "--output-interval", "0.001",
               "--output-file", str(csv)]
    twin = None
    if name == "NXTRobot":
        from hil.twin import Twin, TwinSettings
        twin = Twin(TwinSettings(port=0, latency=0.001, jitter=0.0)).start()
        command += ["--output-interval", "0.04", "--stop-time", "0.4", "--start-values", "server_port", str(twin.port),
                    "require_watchdog", "false"]
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    finally:
        if twin:
            twin.stop()
    assert result.returncode == 0, result.stderr
    if name == "NXTRobot":
        assert len(csv.read_text().splitlines()) == 12
        return
    stop = read_model_description(fmu_dir / f"{name}.fmu").defaultExperiment.stopTime
    assert len(csv.read_text().splitlines()) == round(float(stop) / 1e-3) + 2  # header + rows


def test_same_fmu_loads_many_times_in_one_process(fmu_dir):
    """pythonfmu 0.7 loses the entry module's namespace on a second load; our entry script
    compensates (fmus/build.py)."""
    path = fmu_dir / "Encoder.fmu"
    for _ in range(12):
        with FmuSlave(path) as encoder:
            encoder.initialize(start_values={"phi": 1.0})
            assert encoder.get("count") == 57
    together = [FmuSlave(path).initialize(start_values={"phi": float(k)}) for k in range(4)]
    assert [e.get("count") for e in together] == [0, 57, 114, 171]
    for encoder in together:
        encoder.close()


def test_all_fmus_share_one_process(load):
    slaves = {name: load(name) for name in FMU_NAMES if name != "NXTRobot"}  # that one needs a brick
    slaves["Encoder"].set({"phi": 0.1})
    slaves["DCMotor"].set({"U": 5.0})
    for slave in slaves.values():
        slave.step(1e-3)
    assert slaves["Encoder"].get("count") == 5
    assert slaves["DCMotor"].get("tau") > 0.2
    assert slaves["GyroSensor"].get("counts") > 500


def test_non_positive_step_is_refused_with_a_reason(load):
    body = load("ReactionWheelBody")
    for step in (0.0, -1e-3):
        with pytest.raises(FmuError, match="the step must be positive"):
            body.step(step)


def test_non_finite_input_is_refused(load):
    motor = load("DCMotor")
    motor.set({"U": float("nan")})
    with pytest.raises(FmuError, match="input U is not finite"):
        motor.step(1e-3)


@pytest.mark.parametrize("name, values, bad", [
    ("ReactionWheelBody", {"J_B": -0.04}, "J_B"),
    ("DCMotor", {"R": 0.0}, "R"),
    ("GyroSensor", {"sample_period": 0.0}, "sample_period"),
    ("PlanarKinematics", {"a": -1.0}, "a"),
])
def test_parameter_out_of_range_fails_initialisation(fmu_dir, name, values, bad):
    with FmuSlave(fmu_dir / f"{name}.fmu") as slave:
        with pytest.raises(FmuError, match=rf"initialization failed: parameter {bad} = .* is out of range"):
            slave.initialize(start_values=values)


def test_tunable_parameter_change_is_checked_at_the_next_step(load):
    motor = load("DCMotor")
    run(motor, 1e-3, 5, ["tau"], {"U": 5.0})
    motor.set({"R": -1.0})
    with pytest.raises(FmuError, match="parameter R = -1.0 Ohm is out of range"):
        motor.step(1e-3)


def test_an_error_inside_the_fmu_does_not_crash_the_process(fmu_dir):
    """pythonfmu 0.7 frees an instance twice once a Python exception escapes it; the plumbing
    lets none escape. A division by zero in a getter gives NaN, a logged reason, a refused step."""
    import gc

    for _ in range(3):
        with FmuSlave(fmu_dir / "PlanarKinematics.fmu") as kinematics:
            kinematics.initialize(start_values={"alpha": 0.1})
            kinematics.set({"v_cmd": 1.0, "a": 0.0})
            assert kinematics.get("yaw_rate") != kinematics.get("yaw_rate"), "NaN expected"
            with pytest.raises(FmuError, match="parameter a = 0.0 m is out of range"):
                kinematics.step(1e-3)
        gc.collect()
    with FmuSlave(fmu_dir / "PlanarKinematics.fmu") as kinematics:
        kinematics.initialize()
        kinematics.step(1e-3)




HOST = """
import ctypes, re, sys
from pathlib import Path
folder, identifier = Path(sys.argv[1]), sys.argv[2]
guid = re.search(r'guid="([^"]+)"', (folder / "modelDescription.xml").read_text()).group(1)
fmu = ctypes.CDLL(str(folder / "binaries" / "linux64" / f"{identifier}.so"))
libc = ctypes.CDLL(None)
libc.calloc.restype, libc.calloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t, ctypes.c_size_t]
libc.free.argtypes = [ctypes.c_void_p]
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
ALLOCATE = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)
FREE = ctypes.CFUNCTYPE(None, ctypes.c_void_p)
class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOCATE), ("freeMemory", FREE),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]
callbacks = Callbacks(LOGGER(lambda *message: None), ALLOCATE(libc.calloc), FREE(libc.free), None, None)
fmu.fmi2Instantiate.restype = ctypes.c_void_p
instance = ctypes.c_void_p(fmu.fmi2Instantiate(b"x", 1, guid.encode(), (folder / "resources").as_uri().encode(),
                                               ctypes.byref(callbacks), 0, 0))
double = ctypes.c_double
for call, arguments in (("fmi2SetupExperiment", (0, double(0), double(0), 0, double(0))),
                        ("fmi2EnterInitializationMode", ()), ("fmi2ExitInitializationMode", ()),
                        ("fmi2DoStep", (double(0), double(1e-3), 1)), ("fmi2Terminate", ())):
    assert getattr(fmu, call)(instance, *arguments) == 0, call
fmu.fmi2FreeInstance(instance)
"""  # an FMI 2.0 host in ctypes alone: under valgrind, fmpy's imports (numpy) would double its time


@pytest.mark.crosstool
def test_exit_touches_no_freed_memory_under_valgrind(fmu_dir, tmp_path):
    """pythonfmu 0.7.0's binary resets its interpreter holder after the static destructor
    freed it (hosts aborted at exit: "corrupted double-linked list"); fmus/binary.py repairs
    it. The same FMU with the unrepaired binary shows that valgrind sees the fault. (One
    process each: all pythonfmu binaries share one soname, so a process loads only the first.)"""
    original = (Path(pythonfmu.__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so").read_bytes()
    repaired, unrepaired = tmp_path / "repaired", tmp_path / "unrepaired"
    for folder in (repaired, unrepaired):
        with zipfile.ZipFile(fmu_dir / "Encoder.fmu") as fmu:
            fmu.extractall(folder)
    (unrepaired / "binaries" / "linux64" / "Encoder.so").write_bytes(original)
    hosts = [subprocess.Popen(["valgrind", "--error-limit=no", sys.executable, "-c", HOST, str(folder), "Encoder"],
                              stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONMALLOC": "malloc"})
             for folder in (repaired, unrepaired)]
    faults = []
    for host in hosts:
        _, report = host.communicate(timeout=600)
        assert host.returncode == 0 and "ERROR SUMMARY" in report, report[-2000:]
        faults.append([error for error in re.split(r"^==\d+== *$", report, flags=re.MULTILINE)
                       if "finalizePythonInterpreter" in error])
    repaired_faults, unrepaired_faults = faults
    assert repaired_faults == [] and unrepaired_faults, faults


def _instance(fmu_dir, name, instance, logging, messages):
    """fmpy's FMU2Slave of our FMU ``name``, instantiated, its messages (status, text) appended
    to ``messages`` (a host of its own: no master)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    path = fmu_dir / f"{name}.fmu"
    model = read_model_description(path)
    fmu = FMU2Slave(guid=model.guid, unzipDirectory=extract(path), modelIdentifier=name, instanceName=instance)
    fmu.callbacks_kept = _collecting(messages)
    fmu.instantiate(loggingOn=logging, callbacks=fmu.callbacks_kept)
    return fmu, {v.name: v.valueReference for v in model.modelVariables}


def _collecting(messages):
    from ctypes import byref
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, text: messages.append(
        (status, text.decode())))
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    return callbacks


@pytest.mark.parametrize("logging", [True, False])
def test_failures_are_fmi2_error_for_any_host(fmu_dir, logging):
    """pythonfmu answers a refused step with fmi2Discard and fmi2Terminated (to fmpy's
    simulate_fmu, ecos: "end the run here") and a failed initialisation with fmi2OK; our FMUs'
    front (fmus/front.c) makes both fmi2Error, and the host gets the reason even with logging
    off. Two instances: the first's failure is its own, though pythonfmu may hand its message
    to the logger of the one instantiated after it."""
    messages = []
    motor, motor_refs = _instance(fmu_dir, "DCMotor", "motor", logging, messages)
    body, body_refs = _instance(fmu_dir, "ReactionWheelBody", "body", logging, messages)
    try:
        motor.setReal([motor_refs["R"]], [float("nan")])
        for fmu in (motor, body):
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        assert motor.dll.fmi2ExitInitializationMode(motor.component) == 3
        assert body.dll.fmi2ExitInitializationMode(body.component) == 0
        assert body.dll.fmi2DoStep(body.component, 0.0, 1e-3, 1) == 0
        body.setReal([body_refs["J_B"]], [float("nan")])
        assert body.dll.fmi2DoStep(body.component, 1e-3, 1e-3, 1) == 3
        texts = [text for status, text in messages if status == 3]
        assert any("[motor] parameter R = nan Ohm is not finite" in t for t in texts), texts
        assert any("[body] parameter J_B = nan kg.m2 is not finite" in t for t in texts), texts
    finally:
        for fmu in (body, motor):
            fmu.freeInstance()


def _with_description(fmu: Path, target: Path, change) -> Path:
    """A copy of ``fmu`` whose modelDescription.xml is ``change(text)``."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(target, "w") as copy:
        for entry in source.infolist():
            data = source.read(entry)
            copy.writestr(entry, change(data.decode()).encode() if entry.filename == "modelDescription.xml" else data)
    return target


def test_an_nxtrobot_built_before_the_annotation_changed_still_runs_on_the_wall_clock(fmu_dir, tmp_path):
    """Hardware must never run as fast as the CPU allows: the old RealTime element still counts."""
    from cosim.system import _our_annotation
    old = _with_description(fmu_dir / "NXTRobot.fmu", tmp_path / "NXTRobot.fmu", lambda text: re.sub(
        r'<FMU [^>]*/>', "<RealTime/>", text))
    assert _our_annotation(fmu_dir / "NXTRobot.fmu") == {"honoursDeclaredStarts": "true", "realTime": "true"}
    assert _our_annotation(old)["realTime"] == "true"


def test_a_spoilt_start_value_in_the_model_description_fails_the_initialisation_in_one_line(fmu_dir, tmp_path):
    """Our FMUs start from their modelDescription's start values; one that is no number (which a
    host that does not validate the description lets through) is an error the host hears
    of, not an exception inside the FMU."""
    spoilt = _with_description(fmu_dir / "ReactionWheelBody.fmu", tmp_path / "ReactionWheelBody.fmu",
                               lambda text: re.sub(r'(name="phi_B".*?<Real start=")0.0"', r'\1lots"', text,
                                                   count=1, flags=re.S))
    with FmuSlave(spoilt, model=read_model_description(spoilt, validate=False)) as slave:
        with pytest.raises(FmuError, match=r"initialization failed: modelDescription.xml: the start value 'lots' of "
                                           r"phi_B is not a Real"):
            slave.initialize()
