"""FMUs we did not build with pythonfmu, FMI 2.0 and 3.0 (tests/foreign: C against the headers
fmpy ships), in our master: the same numbers as fmpy's simulate_fmu, an FMU asking to end
the run, typed ports, units by their definitions, capability flags, and one line for each
refusal."""

import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.model_description import read_model_description

import cosim
from cosim.scenario import ScenarioError
from cosim.system import Component, unit_conversion
from helpers import cli, scenario_file

STEP = 0.05


def run(components, algorithm="jacobi", **scenario):
    return cosim.run({"components": components, **scenario, "algorithm": algorithm,
                      "experiment": {"stop": 1.0, "step": STEP}})


def agree(ours, theirs, columns, until=np.inf):
    """Our rows equal fmpy's at the times both have, up to ``until``."""
    times = sorted(set(np.round(ours["time"], 9)) & set(np.round(theirs["time"], 9)))
    times = [t for t in times if t <= until + 1e-9]
    assert len(times) >= 5
    for column, their_column in columns.items():
        mine = {round(t, 9): v for t, v in zip(ours["time"], ours[column])}
        other = {round(t, 9): v for t, v in zip(theirs["time"], theirs[their_column])}
        assert [mine[t] for t in times] == pytest.approx([other[t] for t in times], rel=1e-12, abs=1e-12), column


@pytest.mark.parametrize("name, component", [("stopper", "s"), ("counter3", "c")])
def test_an_fmu_asking_to_end_ends_the_run_cleanly_where_it_asks(foreign_fmu, name, component):
    """FMI 2.0: doStep's fmi2Discard with fmi2Terminated; FMI 3.0: terminateSimulation. The run
    ends at 0.35 s with status terminated, its rows equal to fmpy's up to there."""
    fmu = foreign_fmu(name)
    ours = run({component: {"fmu": str(fmu), "start": {"u": 2.0}}})
    theirs = simulate_fmu(fmu, stop_time=1.0, output_interval=STEP, start_values={"u": 2.0})
    assert ours.summary["status"] == "terminated"
    assert ours.summary["terminated_by"]["component"] == component
    assert ours.summary["terminated_by"]["time"] == pytest.approx(0.35)
    assert ours["time"][-1] == pytest.approx(0.35) and len(ours.data) == 8
    agree(ours, theirs, {f"{component}.x": "x"}, until=0.35)
    assert ours[f"{component}.x"][-1] == pytest.approx(0.7)


def test_the_command_line_says_who_ended_the_run_and_exits_0(tmp_path, foreign_fmu):
    path = scenario_file(tmp_path, {"components": {"s": {"fmu": str(foreign_fmu("stopper")), "start": {"u": 1.0}}},
                                    "experiment": {"stop": 2.0, "step": 0.01}})
    status, out, err = cli("-q", "run", str(path), "-o", str(tmp_path / "out"))
    assert status == 0, err
    assert "s asked to end the simulation in its step from t=0.35 s: the run ends there" in out
    assert (tmp_path / "out" / "result.csv").exists(), "a terminated run's result is the folder's result"


def test_fmi3_and_fmi2_fmus_run_together(foreign_fmu):
    """Stopper (FMI 2.0) feeds Counter3 (FMI 3.0): with Jacobi, Counter3 integrates x = 2 t held
    from each step's start, exactly: x3(t_k) = sum over j < k of 2 t_j h. Stopper ends the run."""
    ours = run({"s": {"fmu": str(foreign_fmu("stopper")), "start": {"u": 2.0}},
                "c": {"fmu": str(foreign_fmu("counter3")), "parameters": {"stop_at": 0.5}}},
               connections=["s.x -> c.u"])
    times = ours["time"]
    expected = np.concatenate([[0.0], np.cumsum(2 * times[:-1] * STEP)])
    assert ours["c.x"] == pytest.approx(expected, abs=1e-12)
    assert list(ours["c.steps"]) == list(range(len(times))), "an Int32 output, recorded"
    assert list(ours["c.positive"]) == [False, False] + [True] * (len(times) - 2), "a Boolean output"
    assert ours.summary["terminated_by"]["component"] == "s"
    assert "not recorded: c.label_out (String)" in " ".join(ours.summary["warnings"])


def test_integer_boolean_enumeration_and_string_ports(foreign_fmu):
    """Ports alone: fmpy's numbers. Then into Counter3: Integer -> Int32, Boolean -> Boolean, an
    Enumeration set by its item's name, a String set by an event and read back."""
    ports = foreign_fmu("ports")
    start = {"n_in": 3, "on_in": True, "mode_in": 3, "label_in": "hi"}
    ours = run({"p": {"fmu": str(ports), "start": start, "parameters": {"scale": 2.0}}})
    theirs = simulate_fmu(ports, stop_time=1.0, output_interval=STEP, start_values={**start, "scale": 2.0})
    agree(ours, theirs, {"p.n_out": "n_out", "p.on_out": "on_out", "p.mode_out": "mode_out", "p.speed": "speed"})
    assert ours["p.speed"][0] == 18.0 and ours["p.n_out"][0] == 6

    labels = []

    def read_label(t, execution):
        labels.append(execution.value("p", "label_out"))
        return True
    coupled = cosim.run({"components": {"p": {"fmu": str(ports), "start": start},
                                        "c": {"fmu": str(foreign_fmu("counter3")), "parameters": {"stop_at": 5}}},
                         "connections": ["p.on_out -> c.hold", "p.n_out -> c.sign",
                                         {"from": "p.speed", "to": "c.u", "gain": 1.0}],  # rad/s into 1: as meant
                         "events": [{"time": 0.5, "set": {"p.on_in": False, "p.mode_in": "slow", "p.label_in": "ho"}}],
                         "experiment": {"stop": 1.0, "step": STEP}}, step_finished=read_label)
    before, after = coupled["time"] < 0.5 - 1e-9, coupled["time"] > 0.5 + 1e-9
    assert set(coupled["p.mode_out"][before]) == {3} and set(coupled["p.mode_out"][after]) == {2}
    assert not coupled["p.on_out"][before].any() and coupled["p.on_out"][after].all()
    # Counter3 integrates sign * u = 6 * 9 while on (hold false), and holds once p.on_out is true
    at_half = np.flatnonzero(np.isclose(coupled["time"], 0.5))[0]
    assert coupled["c.x"][at_half] == pytest.approx(54 * 0.5) and coupled["c.x"][-1] == coupled["c.x"][at_half + 1]
    assert labels[0] == "hi!" and labels[-1] == "ho!"


def test_units_by_definition(foreign_fmu):
    """N*m feeds N.m (the same unit by its definition) untouched; N*m into mN.m is refused unless
    the scenario asks to convert, and then omega is the same: both match fmpy's Load with 1 N m."""
    torque, load = str(foreign_fmu("torque")), str(foreign_fmu("load"))
    theirs = simulate_fmu(load, stop_time=1.0, output_interval=STEP, start_values={"torque": 1.0})
    same = run({"t": {"fmu": torque, "start": {"current": 2.0}}, "l": {"fmu": load}},
               connections=["t.tau -> l.torque"])
    agree(same, theirs, {"l.omega": "omega"})
    with pytest.raises(ScenarioError, match=r"units differ \(N\*m -> mN.m: gain 1000, offset 0\); add "
                                            r"convert_units: true"):
        run({"t": {"fmu": torque}, "l": {"fmu": load}}, connections=["t.tau -> l.torque_mNm"])
    converted = run({"t": {"fmu": torque, "start": {"current": 2.0}}, "l": {"fmu": load}},
                    connections=[{"from": "t.tau", "to": "l.torque_mNm", "convert_units": True}])
    agree(converted, theirs, {"l.omega": "omega"})
    explicit = run({"t": {"fmu": torque, "start": {"current": 2.0}}, "l": {"fmu": load}},
                   connections=[{"from": "t.tau", "to": "l.torque_mNm", "gain": 1.0}])
    assert explicit["l.omega"][-1] == pytest.approx(converted["l.omega"][-1] / 1000), "the user's gain, as given"


def test_offsets_convert_through_si(foreign_fmu):
    """K -> degC: gain 1, offset -273.15 (both through SI: factor * value + offset)."""
    path = foreign_fmu("load")
    model = read_model_description(path)
    load = Component("l", path, model, {v.name: v for v in model.modelVariables}, 1, {})
    assert unit_conversion(load, load.variables["temperature_K"], load, load.variables["temperature"]) == \
        pytest.approx((1.0, -273.15))
    with pytest.raises(ValueError, match=r"different dimensions \(rad/s -> degC\)"):
        unit_conversion(load, load.variables["omega"], load, load.variables["temperature"])


@pytest.mark.parametrize("case, components, extra, message", [
    ("a parameter above its max", {"t": {"fmu": "torque", "parameters": {"k_t": 5.0}}}, {},
     r"components\.t\.parameters\.k_t: 5 is out of k_t's range: it must lie in \[0, 2\]"),
    ("a fixed step cut short", {"t": {"fmu": "torque", "step_multiple": 3}}, {},
     r"Torque cannot handle a variable communication step size, and with step_multiple 3"),
    ("once per process, twice", {"p": {"fmu": "ports"}, "q": {"fmu": "ports"}}, {},
     r"components\.q\.fmu: Ports\.fmu can be instantiated only once per process"),
    ("a signal into an Integer input", {"p": {"fmu": "ports"}}, {"inputs": {"p.n_in": {"signal": "constant", "value": 1}}},
     r"inputs\.p\.n_in: p\.n_in is an Integer input; signals drive Real inputs"),
    ("a Real into an Int32", {"s": {"fmu": "stopper"}, "c": {"fmu": "counter3"}}, {"connections": ["s.x -> c.sign"]},
     r"a Real output cannot feed an Integer input"),
])
def test_refusals_are_one_line(foreign_fmu, case, components, extra, message):
    for spec in components.values():
        spec["fmu"] = str(foreign_fmu(spec["fmu"]))
    with pytest.raises(ScenarioError, match=message) as caught:
        run(components, **extra)
    assert "\n" not in str(caught.value)


def _with_binary(fmu, folder, name, binary: bytes | None, platform="linux64"):
    """A copy of ``fmu`` whose Linux binary is ``binary`` (None: in a folder for ``platform``)."""
    copy = folder / name
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(copy, "w") as target:
        for entry in source.namelist():
            data = source.read(entry)
            if entry.startswith("binaries/"):
                entry = entry.replace("linux64", platform) if binary is None else entry
                data = data if binary is None else binary
            target.writestr(entry, data)
    return copy


def test_an_fmu_without_a_binary_for_this_machine_is_one_line_at_validate(tmp_path, foreign_fmu):
    lowpass = foreign_fmu("lowpass")
    for name, binary, platform, expected in [
            ("windows_only.fmu", None, "win64", "has no binary for this platform (binaries/linux64/lowpass.so is "
                                                "missing; it has win64)"),
            ("garbage.fmu", b"MZ not an ELF file", "linux64", "cannot be instantiated"),
            ("arm.fmu", b"\x7fELF\x02\x01\x01" + bytes(9) + b"\x03\x00\xb7\x00" + bytes(44), "linux64",
             "cannot be instantiated")]:
        path = scenario_file(tmp_path, {"components": {"f": {"fmu": str(_with_binary(lowpass, tmp_path, name, binary,
                                                                                      platform))}},
                                        "experiment": {"stop": 0.1, "step": 0.01}}, name=f"{name}.yaml")
        status, out, err = cli("validate", str(path))
        assert status == 1 and expected in err, (name, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        assert "valid" not in out


def test_an_instantiation_refused_is_one_line(tmp_path, foreign_fmu):
    """Ports refuses a second instance in a process; our run says so, with the FMU's reason."""
    ports = foreign_fmu("ports")
    unzipped = tmp_path / "ports"
    with zipfile.ZipFile(ports) as archive:
        archive.extractall(unzipped)
    from cosim.slave import open_slave
    first = open_slave(ports, "first", unzip_dir=unzipped)
    try:
        with pytest.raises(cosim.slave.FmuError, match="second: Ports.fmu cannot be instantiated: only one instance "
                                                       "per process"):
            open_slave(ports, "second", unzip_dir=unzipped)
    finally:
        first.close()
    shutil.rmtree(unzipped)


def test_fmpy_logs_safely_after_our_instances_are_gone(foreign_fmu):
    """fmpy's proxy that formats FMU messages keeps one logger for the whole process; ours, once
    given, must outlive every instance: an FMU of fmpy's logging after ours were freed crashed
    the process (in a process of its own here, so that a crash fails only this test)."""
    script = (f"from cosim.slave import FmuSlave; from fmpy import simulate_fmu\n"
              f"FmuSlave({str(foreign_fmu('lowpass'))!r}).initialize().close()\n"
              f"import gc; gc.collect()\n"
              f"print(simulate_fmu({str(foreign_fmu('stopper'))!r}, stop_time=1.0, output_interval=0.05)[-1][0])\n")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and result.stdout.strip() == "0.35", result.stderr[-400:]
