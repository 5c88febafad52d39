"""The master's behaviour: signals, events, multi-rate, recording, results, failures, loops,
a foreign FMU written in C, and the command line."""

import json
import math
import subprocess

import numpy as np
import pytest
from fmpy.util import read_csv

import cosim
from helpers import cli, console_script, cosim_root
from cosim.observers import Progress, ThinnedHistory
from cosim.scenario import ScenarioError

ROBOT = cosim_root() / "scenarios" / "params" / "robot.yaml"


def robot_from_a_lean(stop):
    """The shipped robot (motor and body), the body 0.05 rad from upright and at rest."""
    return {"include": ROBOT,
            "components": {"body": {"start": {"phi_B": 0.05, "v": 0, "alpha": 0, "alpha_dot": 0}}},
            "experiment": {"stop": stop, "step": 0.001}}


def test_signals_reach_their_inputs(tmp_path):
    (tmp_path / "u.csv").write_text("time,U\n0,0\n0.5,5\n1,-5\n")
    kinds = {
        "constant": ({"signal": "constant", "value": 2.5}, lambda t: 2.5),
        "step": ({"signal": "step", "time": 0.3, "before": 1, "after": 4}, lambda t: 4.0 if t >= 0.3 else 1.0),
        "ramp": ({"signal": "ramp", "slope": 2, "start_time": 0.2, "end_time": 0.6, "offset": 1},
                 lambda t: 1 + 2 * (min(max(t, 0.2), 0.6) - 0.2)),
        "sine": ({"signal": "sine", "amplitude": 3, "frequency": 2, "phase": 0.5, "offset": 1},
                 lambda t: 1 + 3 * math.sin(4 * math.pi * t + 0.5)),
        "chirp": ({"signal": "chirp", "amplitude": 1, "f0": 1, "f1": 5, "duration": 1},
                  lambda t: math.sin(2 * math.pi * (t + 2 * t * t))),
        "table": ({"signal": "table", "file": "u.csv"}, lambda t: np.interp(t, [0, 0.5, 1], [0, 5, -5])),
    }
    scenario = {"components": {f"m_{kind}": {"fmu": "DCMotor"} for kind in kinds},
                "inputs": {f"m_{kind}.U": signal for kind, (signal, _) in kinds.items()},
                "experiment": {"stop": 1.0, "step": 0.01},
                "record": {"variables": [f"m_{kind}.U" for kind in kinds]}}
    data = cosim.run(scenario, folder=tmp_path).data
    for kind, (_, expected) in kinds.items():
        np.testing.assert_allclose(data[f"m_{kind}.U"], [expected(t) for t in data["time"]], atol=1e-9,
                                   err_msg=kind)


def test_prbs_is_a_maximal_length_sequence():
    data = cosim.run({"components": {"m": {"fmu": "DCMotor", "parameters": {"c3": 0.0, "R": 5.0}}},
                      "inputs": {"m.U": {"signal": "prbs", "amplitude": 2, "bit_time": 0.01, "order": 5, "seed": 3}},
                      "experiment": {"stop": 0.62, "step": 0.01},
                      "record": {"variables": ["m.U"]}}).data
    bits = data["m.U"][:62] > 0
    assert set(np.abs(data["m.U"])) == {2.0}
    assert np.array_equal(bits[:31], bits[31:62]), "period 2^5 - 1 = 31 bits"
    assert bits[:31].sum() == 16, "a maximal-length sequence has 2^(n-1) ones per period"


def test_an_event_is_the_same_as_a_step_signal(tmp_path):
    falling = {"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.02}}},
               "experiment": {"stop": 0.5, "step": 0.001},
               "record": {"variables": ["body.phi_B"]}}
    with_events = cosim.run({**falling, "events": [{"time": 0.2, "set": {"body.tau_ext": -0.5}},
                                                   {"time": 0.3, "set": {"body.tau_ext": 0.0}}]}).data
    (tmp_path / "push.csv").write_text("time,tau\n0,0\n0.2,-0.5\n0.3,0\n")
    push = {"signal": "table", "file": "push.csv", "interpolation": "previous"}
    with_table = cosim.run({**falling, "inputs": {"body.tau_ext": push}}, folder=tmp_path).data
    np.testing.assert_array_equal(with_events["body.phi_B"], with_table["body.phi_B"])
    assert with_events["body.phi_B"][-1] < 0, "the push turned the fall around"


def test_tunable_parameter_event():
    data = cosim.run({"components": {"m": {"fmu": "DCMotor", "parameters": {"c3": 0.0, "R": 5.0}}},
                      "inputs": {"m.U": {"signal": "constant", "value": 5}},
                      "events": [{"time": 0.5, "set": {"m.R": 10.0}}],
                      "experiment": {"stop": 1.0, "step": 0.1},
                      "record": {"variables": ["m.i"]}}).data
    assert data["m.i"][0] == pytest.approx(1.0) and data["m.i"][-1] == pytest.approx(0.5)


def test_multi_rate_component_holds_between_its_steps():
    gyro = {"fmu": "GyroSensor", "step_multiple": 10, "parameters": {"noise_std": 0.0, "sample_period": 0.001}}
    data = cosim.run({"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.1}}, "gyro": gyro},
                      "connections": ["body.omega_B -> gyro.omega"],
                      "experiment": {"stop": 0.3, "step": 0.001},
                      "record": {"variables": ["body.omega_B", "gyro.counts"]}}).data
    counts = data["gyro.counts"]
    changes = np.nonzero(np.diff(counts))[0] + 1
    assert len(changes) > 5 and all(k % 10 == 0 for k in changes)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_the_compiled_step_programs_skip_only_what_is_redundant(monkeypatch, algorithm):
    """Step multiples 1, 3 and 7 (21 phases), events: the programs compiled per phase, which
    skip the reads and writes a Gauss-Seidel step made redundant or overwrites, give what a
    point that reads and writes everything gives, bit for bit."""
    from cosim.algorithm import FixedStepAlgorithm
    scenario = {"components": {"motor": {"fmu": "DCMotor", "start": {"U": 3.0}},
                               "body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.1}},
                               "gyro": {"fmu": "GyroSensor", "step_multiple": 3},
                               "encoder": {"fmu": "Encoder", "step_multiple": 7}},
                "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega", "body.omega_B -> gyro.omega",
                                "motor.i -> gyro.load", "body.phi_rel -> encoder.phi"],
                "events": [{"time": 0.05, "set": {"motor.U": -2.0}}, {"time": 0.12, "set": {"gyro.omega_range": 5.0}}],
                "experiment": {"stop": 0.2, "step": 0.001}, "algorithm": algorithm,
                "record": {"variables": ["body.tau", "motor.tau", "motor.i", "body.phi_B", "body.omega_rel",
                                         "gyro.counts", "encoder.count"]}}
    compiled = cosim.run(scenario).data
    np.testing.assert_array_equal(compiled["body.tau"], compiled["motor.tau"])  # a recorded input is current
    monkeypatch.setattr(FixedStepAlgorithm, "_point_ops",  # every op of the active components
                        lambda self, active, unchanged, last=False: [op.emit for op in self.plan if op.members & active])
    everything = cosim.run(scenario).data
    assert compiled.dtype.names == everything.dtype.names and len(compiled) == 201
    for name in compiled.dtype.names:
        np.testing.assert_array_equal(compiled[name], everything[name], err_msg=name)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_multi_rate_controller_s_held_output_is_written_and_read_only_when_it_changes(monkeypatch, algorithm):
    """balance_from_5deg's shape, shortened: a controller every 5th macro step drives the
    motor's voltage, which the motor's torque and current depend on directly; the encoder's
    count depends on its angle. Between the controller's points the held voltage is not
    written again, and with Gauss-Seidel the motor and the encoder are not read again (their
    reads after the step hold). The programs give what a point that reads and writes
    everything gives, bit for bit, across an event on the controller and one on the body."""
    from cosim.algorithm import FixedStepAlgorithm
    from cosim.execution import Execution
    from cosim.scenario import load_scenario
    from cosim.system import build_system
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.05}},
                               "motor": {"fmu": "DCMotor", "parameters": {"n_motors": 2}},
                               "gyro": {"fmu": "GyroSensor", "parameters": {"noise_std": 0.0}},
                               "encoder": {"fmu": "Encoder"},
                               "controller": {"fmu": "BalanceController", "step_multiple": 5, "parameters": {
                                   "sample_period": 0.005, "calibration_time": 0.02, "phi_B_initial": 0.05}}},
                "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega", "body.omega_B -> gyro.omega",
                                {"from": "motor.i", "to": "gyro.load", "gain": 2.0}, "body.phi_rel -> encoder.phi",
                                "gyro.counts -> controller.gyro_counts", "encoder.count -> controller.encoder_count",
                                "controller.U -> motor.U"],
                "events": [{"time": 0.031, "set": {"controller.K_phi_B": -6.0}},
                           {"time": 0.077, "set": {"body.tau_ext": 0.05}}],
                "experiment": {"stop": 0.15, "step": 0.001}, "algorithm": algorithm,
                "record": {"variables": ["body.phi_B", "motor.tau", "motor.i", "motor.U", "controller.U",
                                         "encoder.count"]}}
    execution = Execution(build_system(load_scenario(scenario))).initialize()
    try:
        def calls(k, component):  # the FMI calls to ``component`` at the point of macro step k
            point = execution.algorithm._program(k)[0]
            names = [n for n, v in point.__globals__.items() if v is execution.slaves[component].handle]
            return sum(f"({name}," in line for name in names for line in point.source.splitlines())
        counts = {(k, c): calls(k, c) for k in (5, 6) for c in ("motor", "encoder")}
    finally:
        execution.close()
    if algorithm == "jacobi":  # the voltage, then the torque and current read again (they depend on it)
        assert (counts[5, "motor"], counts[6, "motor"], counts[6, "encoder"]) == (3, 2, 2), counts
    else:  # the reads after the steps hold; the voltage is written when the controller gives one
        assert (counts[5, "motor"], counts[6, "motor"], counts[6, "encoder"]) == (2, 0, 0), counts
    compiled = cosim.run(scenario).data
    monkeypatch.setattr(FixedStepAlgorithm, "_point_ops",  # every op of the active components
                        lambda self, active, unchanged, last=False: [op.emit for op in self.plan if op.members & active])
    everything = cosim.run(scenario).data
    for name in compiled.dtype.names:
        np.testing.assert_array_equal(compiled[name], everything[name], err_msg=name)
    assert len(set(compiled["controller.U"])) > 5, "the controller acted"


def test_a_callback_that_sets_variables_runs_on_to_the_stop_as_a_caller_stepping_would():
    """execution.set() from step_finished: the run goes on to its stop, the next point reads
    the components anew, and the rows equal those of a caller making the steps one by one."""
    from cosim.execution import Execution
    from cosim.recording import Recorder
    from cosim.scenario import load_scenario
    from cosim.system import build_system
    scenario = {"components": {"motor": {"fmu": "DCMotor", "start": {"U": 2.0}}, "body": {"fmu": "ReactionWheelBody"}},
                "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega"],
                "experiment": {"stop": 0.1, "step": 0.001}, "algorithm": "gauss-seidel",
                "record": {"variables": ["motor.tau", "motor.U", "body.omega_W"]}}

    def push(t, execution):
        if round(t * 1000) in (20, 21, 60):
            execution.set("motor", {"U": -round(t * 1000) / 10})
        return True

    called = cosim.run(scenario, step_finished=push).data
    system = build_system(load_scenario(scenario))
    recorder = Recorder([f"{c}.{v}" for c, v in system.record], [system.components[c].variables[v].type
                                                                   for c, v in system.record])
    execution = Execution(system, observers=[recorder]).initialize()
    try:
        while execution.step(push):
            if execution.step_index > system.scenario.steps:
                break
    finally:
        execution.close()
        recorder.close()
    stepped = recorder.data()
    assert len(called) == 101 and called["time"][-1] == pytest.approx(0.1)
    for name in called.dtype.names:
        np.testing.assert_array_equal(called[name], stepped[name], err_msg=name)
    assert called["motor.U"][61] == -6.0 and called["motor.tau"][61] < 0 < called["motor.tau"][19]


def test_decimation_and_default_record(tmp_path):
    results = cosim.run({"components": {"body": {"fmu": "ReactionWheelBody"}},
                         "experiment": {"stop": 1.0, "step": 0.001},
                         "record": {"decimation": 10}}, tmp_path)
    data = read_csv(str(results.csv))
    assert len(data) == 101
    assert set(data.dtype.names) == {"time", "body.phi_B", "body.omega_B", "body.omega_W", "body.phi_W",
                                     "body.omega_rel", "body.phi_rel", "body.on_ground"}


def test_summary_and_plots(tmp_path):
    plots = [{"title": "Lean", "file": "lean.png", "signals": ["body.phi_B", "motor.tau"]},
             {"file": "xy.png", "x": "body.phi_B", "signals": ["body.omega_B"]}]
    results = cosim.run({**robot_from_a_lean(stop=0.2), "plots": plots}, tmp_path, timing=True)
    summary = json.loads((results.folder / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["macro_steps"] == 200
    assert set(summary["fmu_call_time_s"]) == {"body", "motor"} and min(summary["fmu_call_time_s"].values()) > 0
    assert 0 < summary["master_time_s"] < summary["wall_time_s"]
    untimed = cosim.run(robot_from_a_lean(stop=0.2)).summary
    assert untimed["fmu_call_time_s"] is None and untimed["master_time_s"] is None
    assert summary["real_time_factor"] > 0 and summary["versions"]["fmpy"]
    assert any("body.tau_ext" in w for w in summary["warnings"])
    for name in ("lean.png", "xy.png"):
        assert (results.folder / name).stat().st_size > 5000


def test_a_failing_fmu_stops_the_run_and_keeps_the_rows(tmp_path):
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.05}}},
                "events": [{"time": 0.25, "set": {"body.J_B": math.nan}}],
                "experiment": {"stop": 1.0, "step": 0.001}}
    with pytest.raises(cosim.RunError) as caught:
        cosim.run(scenario, tmp_path)
    message = str(caught.value)
    assert "body: doStep failed at t=0.25 s: parameter J_B = nan kg.m2 is not finite" in message
    assert f"kept in {tmp_path / 'failed'}" in message
    data = read_csv(str(tmp_path / "failed" / "result.csv"))
    assert data["time"][-1] == pytest.approx(0.25) and len(data) == 251
    summary = json.loads((tmp_path / "failed" / "summary.json").read_text())
    assert summary["status"] == "failed" and "J_B" in summary["error"]


def test_nan_output_of_a_foreign_fmu_stops_the_run(lowpass_fmu):
    scenario = {"components": {"f": {"fmu": lowpass_fmu}},
                "inputs": {"f.u": {"signal": "constant", "value": 1}},
                "events": [{"time": 0.1, "set": {"f.k": math.nan}}],
                "experiment": {"stop": 1.0, "step": 0.01}}
    with pytest.raises(cosim.RunError, match=r"f: output y_gain is nan at t=0.1 s"):
        cosim.run(scenario)


def test_foreign_c_fmu_runs_next_to_ours(lowpass_fmu):
    """The C low-pass filter smooths an 8 V step into the motors: exact first-order response."""
    held_body = {"parameters": {"J_B": 1.0e6, "k_B": 1.0e6},
                 "start": {"tau_ext": 0, "v": 0, "alpha": 0, "alpha_dot": 0}}
    data = cosim.run({"include": ROBOT,
                      "components": {"filter": {"fmu": lowpass_fmu, "parameters": {"T": 0.05}}, "body": held_body},
                      "connections": ["filter.y -> motor.U"],
                      "inputs": {"filter.u": {"signal": "step", "time": 0.1, "after": 8.0}},
                      "experiment": {"stop": 0.5, "step": 0.001},
                      "record": {"variables": ["filter.y", "motor.U_applied", "body.omega_W"]}}).data
    t = data["time"]
    expected = np.where(t >= 0.1 - 1e-9, 8.0 * (1 - np.exp(-(t - 0.1) / 0.05)), 0.0)
    np.testing.assert_allclose(data["filter.y"], expected, atol=1e-9)
    np.testing.assert_allclose(data["motor.U_applied"], data["filter.y"], atol=1e-12)
    assert data["body.omega_W"][-1] > 10.0


def test_algebraic_loop_is_solved_to_the_stated_tolerance():
    """Two motors, each one's torque setting the other's speed: tau = c (U - k_e g tau_other)."""
    linear = {"c3": 0.0, "k_e": 0.5, "k_t": 0.5, "R": 5.0}  # without the driver drop: tau = c (U - k_e omega)
    results = cosim.run({"components": {"a": {"fmu": "DCMotor", "parameters": linear, "start": {"U": 6.0}},
                                        "b": {"fmu": "DCMotor", "parameters": linear, "start": {"U": -2.0}}},
                         "connections": [{"from": "a.tau", "to": "b.omega", "gain": 5.0},
                                         {"from": "b.tau", "to": "a.omega", "gain": 5.0}],
                         "experiment": {"stop": 0.01, "step": 0.001},
                         "algorithm": {"name": "jacobi", "loop_tolerance": 1.0e-12},
                         "record": {"variables": ["a.tau", "b.tau"]}})
    c, k_e, g = 0.5 / 5.0, 0.5, 5.0
    matrix = np.array([[1, c * k_e * g], [c * k_e * g, 1]])
    tau_a, tau_b = np.linalg.solve(matrix, [c * 6.0, c * -2.0])
    assert results["a.tau"][-1] == pytest.approx(tau_a, rel=1e-10)
    assert results["b.tau"][-1] == pytest.approx(tau_b, rel=1e-10)
    assert any("algebraic loop" in w and "a.tau" in w for w in results.summary["warnings"])


def test_algebraic_loop_without_rollback_is_refused(lowpass_fmu):
    scenario = {"components": {"f": {"fmu": lowpass_fmu}, "m": {"fmu": "DCMotor"}},
                "connections": ["f.y_gain -> m.U", {"from": "m.tau", "to": "f.u", "gain": 1.0e-3}],
                "experiment": {"stop": 0.1, "step": 0.001}}
    with pytest.raises(ScenarioError, match=r"algebraic loop .*f\.u.*: f cannot get and set its FMU state"):
        cosim.run(scenario)


def test_gauss_seidel_and_jacobi_differ_by_the_coupling_error_only():
    scenario = robot_from_a_lean(stop=0.5)
    scenario["components"]["motor"] = {"parameters": {"torque_law": 1}}
    scenario["inputs"] = {"motor.U": {"signal": "sine", "amplitude": 6, "frequency": 2}}
    gs = cosim.run(scenario, algorithm="gauss-seidel").data
    jacobi = cosim.run(scenario, algorithm="jacobi").data
    difference = np.abs(gs["body.omega_W"] - jacobi["body.omega_W"]).max()
    assert 0 < difference < 0.1


def test_set_and_stop_time_overrides():
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody"}}, "experiment": {"stop": 1.0, "step": 0.001}}
    data = cosim.run(scenario, set_values={"body.phi_B": 0.3}, stop_time=0.1).data
    assert data["time"][-1] == pytest.approx(0.1) and data["body.phi_B"][0] == 0.3


def test_thinned_history_stays_bounded():
    history = ThinnedHistory(limit=100)
    for k in range(100_000):
        history.record([k * 1e-3, k])
    assert len(history.rows) < 100
    assert history.rows[0][0] == 0.0 and history.rows[-1][0] > 99.0


def test_progress_bar_draws_only_on_request(capsys):
    import io
    stream = io.StringIO()
    bar = Progress(100, enabled=True, stream=stream)
    bar._next_draw = 0.0
    bar.update(50, 0.5)
    bar.close()
    assert "50.0%" in stream.getvalue()
    silent = io.StringIO()
    Progress(100, enabled=False, stream=silent).update(50, 0.5)
    assert silent.getvalue() == ""
    runs = io.StringIO()
    bar = Progress(10, enabled=True, stream=runs, unit="runs")
    bar._next_draw = 0.0
    bar.update(3)
    bar.update(10)  # too soon after the last to be drawn: close draws it
    bar.close()
    assert "3 of 10 runs" in runs.getvalue() and runs.getvalue().endswith("100.0%  10 of 10 runs      0 s left \n")
    counted = io.StringIO()  # a count without a total (a fit's runs)
    bar = Progress(None, enabled=True, stream=counted, unit="runs")
    bar._next_draw = 0.0
    bar.update(7)
    bar.update(31)
    bar.close()
    assert counted.getvalue().startswith("\r7 runs, 0 s") and counted.getvalue().endswith("\r31 runs, 0 s \n")


def test_version_and_no_progress_options(monkeypatch):
    version = subprocess.run([console_script("singletrack"), "--version"], capture_output=True, text=True, timeout=60)
    assert version.returncode == 0 and version.stdout.startswith("singletrack ") and version.stdout.count(".") >= 2
    monkeypatch.setattr(Progress, "ENABLED", None)  # put back after the test
    code, _, _ = cli("-q", "fmus", "Encoder")
    assert code == 0 and Progress.ENABLED is False


def test_cli_run_lists_runs_and_validates(tmp_path):
    listing = subprocess.run([console_script("singletrack"), "run"], capture_output=True, text=True, timeout=120)
    assert listing.returncode == 0 and "open_loop_fall.yaml" in listing.stdout
    scenario = cosim_root() / "scenarios" / "open_loop_fall.yaml"
    check = subprocess.run([console_script("singletrack"), "validate", str(scenario)], capture_output=True,
                           text=True, timeout=120)
    assert check.returncode == 0 and "valid" in check.stdout
    result = subprocess.run([console_script("singletrack"), "run", str(scenario), "-o", str(tmp_path),
                             "--set", "body.phi_B=0.2", "--stop-time", "0.3", "--algorithm", "jacobi"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    data = read_csv(str(tmp_path / "result.csv"))
    assert data["body.phi_B"][0] == 0.2 and data["time"][-1] == pytest.approx(0.3)
    assert (tmp_path / "lean.png").exists()


def _simulated_scenarios():
    """The shipped scenarios that need no brick (tests/test_hil.py runs the others against the
    simulated one)."""
    from cosim.scenario import load_scenario
    return [path for path in sorted((cosim_root() / "scenarios").glob("*.yaml"))
            if all(c.fmu != "NXTRobot" for c in load_scenario(path).components.values())]


@pytest.mark.parametrize("path", _simulated_scenarios(), ids=lambda path: path.stem)
def test_shipped_scenarios_validate_and_run(tmp_path, path):
    """Every shipped scenario runs (the long drift study for its first 10 s; see test_controllers),
    within the motors' reach: a controller's torque reaches every body through a DCMotor, and
    no reaction wheel turns, relative to its body, as fast as eq. 42's no-load speed at U_max
    while the body is up (a falling body may drive the motor beyond it)."""
    from cosim.scenario import load_scenario
    from cosim.system import build_system
    no_load_speed = 1.7793 * 8.17 - 0.1545  # eq. 42 at U_max, rad/s
    scenario = load_scenario(path)
    system = build_system(scenario)
    bodies = [name for name, c in system.components.items() if c.model.modelName == "ReactionWheelBody"]
    for connection in system.connections:
        (source, _), (target, variable) = connection.source, connection.target
        if target in bodies and variable == "tau":
            assert system.components[source].model.modelName == "DCMotor", (source, target)
    fastest = dict.fromkeys(bodies, 0.0)

    def track(time, execution):
        for body in bodies:
            if abs(execution.value(body, "phi_B")) < 0.5:
                fastest[body] = max(fastest[body], abs(execution.value(body, "omega_rel")))
        return True

    results = cosim.run(path, tmp_path, progress=False, stop_time=min(scenario.stop, 10.0), step_finished=track)
    assert results.summary["status"] == "completed"
    assert results.plots and all(p.stat().st_size > 5000 for p in results.plots)
    assert all(speed < no_load_speed for speed in fastest.values()), fastest


def test_long_run_failure_keeps_every_row_before_it(tmp_path):
    """Runs of 10 000 rows and more are written by a writer process; a failure keeps them all."""
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody", "parameters": {"ground_contact": False},
                                        "start": {"phi_B": 3.14}}},
                "events": [{"time": 12.0, "set": {"body.J_B": 0.0}}],
                "experiment": {"stop": 15.0, "step": 0.001},
                "record": {"variables": ["body.phi_B", "body.on_ground"]}}
    with pytest.raises(cosim.RunError, match="t=12 s"):
        cosim.run(scenario, tmp_path)
    data = read_csv(str(tmp_path / "failed" / "result.csv"))
    assert len(data) == 12001 and data["time"][-1] == pytest.approx(12.0)
    assert set(data["body.on_ground"]) == {0}


def test_result_mat_holds_the_columns_as_structs_per_component(tmp_path):
    from scipy.io import loadmat
    results = cosim.run({"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.1}}},
                         "experiment": {"stop": 0.1, "step": 0.001},
                         "record": {"variables": ["body.phi_B", "body.on_ground"], "mat": True}}, tmp_path)
    mat = loadmat(str(tmp_path / "result.mat"), squeeze_me=True)
    assert np.array_equal(mat["time"], results["time"]) and len(mat["time"]) == 101
    assert np.array_equal(mat["body"]["phi_B"].item(), results["body.phi_B"])
    assert np.array_equal(mat["body"]["on_ground"].item(), results["body.on_ground"].astype(float))


def test_a_cut_off_record_keeps_its_complete_blocks(tmp_path):
    """A run killed while writing a block: the blocks before it give the CSV (and the data);
    ``python -m cosim.recording FOLDER`` makes it."""
    from cosim.recording import ROWS_PER_BLOCK, Recorder, main
    recorder = Recorder(["a", "flag"], ["Real", "Boolean"], tmp_path)
    for k in range(2 * ROWS_PER_BLOCK + 10):
        recorder.record([k * 1e-3, k / 3, k % 2])
    recorder._file.close()  # killed: no last block, no end mark, no CSV
    blocks = tmp_path / "result.rows"
    blocks.write_bytes(blocks.read_bytes()[:-100])  # the second block cut off too
    assert main([str(tmp_path)]) == 0
    data = read_csv(str(tmp_path / "result.csv"))
    assert len(data) == ROWS_PER_BLOCK and data["a"][-1] == (ROWS_PER_BLOCK - 1) / 3
    assert list(data["flag"][:3]) == [0, 1, 0]
    assert np.array_equal(recorder.data()["a"], data["a"])


@pytest.mark.parametrize("rows", [100, 10_001], ids=["in the run", "by the writer process"])
def test_a_record_of_many_columns_is_written_whole(tmp_path, rows):
    """400 columns: a block's header is larger than numpy reads by default; from
    WRITER_FROM_ROWS (10 000) rows on a second process writes the CSV."""
    from cosim.recording import Recorder
    columns = [f"c{i}.x" for i in range(400)]
    recorder = Recorder(columns, ["Real"] * 400, tmp_path, expected_rows=rows)
    for k in range(rows):
        recorder.record([k * 1e-3] + [float(k)] * 400)
    recorder.close()
    data = read_csv(str(tmp_path / "result.csv"))
    assert len(data) == rows and data["c399.x"][-1] == rows - 1 and len(recorder.data()) == rows


@pytest.mark.parametrize("writer", ["follows to the end", "killed"])
def test_the_csv_writer_process_is_out_of_ctrl_c_s_reach_and_not_needed(tmp_path, writer):
    """Long runs have their CSV written by a second process as the blocks arrive, in a session
    of its own (Ctrl-C at the terminal signals the run's process group, not it); killed, the
    run writes the CSV itself when it closes."""
    import os
    import signal
    from cosim.recording import ROWS_PER_BLOCK, WRITER_FROM_ROWS, Recorder
    recorder = Recorder(["a"], ["Real"], tmp_path, expected_rows=WRITER_FROM_ROWS)
    for k in range(3 * ROWS_PER_BLOCK + 5):
        recorder.record([k * 1e-3, float(k)])
    assert os.getpgid(recorder._writer.pid) != os.getpgid(0)
    if writer == "killed":
        recorder._writer.send_signal(signal.SIGKILL)
    recorder.close()
    assert recorder._writer.returncode == (-signal.SIGKILL if writer == "killed" else 0)
    data = read_csv(str(tmp_path / "result.csv"))
    assert len(data) == 3 * ROWS_PER_BLOCK + 5 and list(data["a"]) == list(range(3 * ROWS_PER_BLOCK + 5))


@pytest.mark.crosstool
@pytest.mark.parametrize("which", ["c", "ours"])
def test_a_mapping_in_memory_is_fmpy_s_simulation(tmp_path, monkeypatch, lowpass_fmu, fmu_dir, which):
    """The front door with a mapping and no result folder writes no file and returns, column
    by column, what fmpy.simulate_fmu computes for the same FMU and start values: the same
    communication points, values to the last bits (fmpy steps by next point minus this one,
    the master by the fixed step)."""
    from fmpy import simulate_fmu
    fmu, start = (lowpass_fmu, {"u": 1.0, "T": 0.05}) if which == "c" else \
        (fmu_dir / "ReactionWheelBody.fmu", {"phi_B": 0.05})
    monkeypatch.chdir(tmp_path)
    results = cosim.run({"components": {"f": {"fmu": str(fmu), "start": {k: v for k, v in start.items() if k != "T"},
                                              "parameters": {k: v for k, v in start.items() if k == "T"}}},
                         "experiment": {"stop": 0.5, "step": 0.01}})
    assert results.folder is None and list(tmp_path.iterdir()) == [], "nothing is written"
    reference = simulate_fmu(str(fmu), stop_time=0.5, output_interval=0.01, start_values=start)
    assert len(results.data) == len(reference) == 51
    outputs = [name for name in reference.dtype.names if name != "time"]
    assert outputs, "the FMU has outputs to compare"
    assert np.array_equal(results["time"], reference["time"])
    for name in outputs:
        assert np.allclose(results[f"f.{name}"], reference[name], rtol=1e-12, atol=1e-15), name


def test_a_prepared_system_runs_again_as_a_fresh_run_does(tmp_path, fmu_dir):
    """prepare() reads and extracts once; each run starts from the scenario's start values
    with its own set_values, and equals a run of its own bit for bit."""
    loop = {"components": {"body": {"fmu": str(fmu_dir / "ReactionWheelBody.fmu")}},
            "experiment": {"stop": 0.3, "step": 0.001}, "record": {"variables": ["body.phi_B"]}}
    with cosim.prepare(loop) as prepared:
        runs = [prepared.run(set_values={"body.phi_B": lean}).data for lean in (0.05, 0.1, 0.05)]
    alone = cosim.run(loop, set_values={"body.phi_B": 0.1}).data
    assert np.array_equal(runs[1], alone)
    assert np.array_equal(runs[0], runs[2]), "a run leaves nothing behind for the next"
    assert runs[1]["body.phi_B"][-1] > runs[0]["body.phi_B"][-1] > 0.05, "each run falls from its own lean"


def test_step_finished_ends_a_run_and_says_so(fmu_dir):
    """As fmpy's step_finished: False ends the run after that communication point."""
    loop = {"components": {"body": {"fmu": str(fmu_dir / "ReactionWheelBody.fmu"), "start": {"phi_B": 0.2}}},
            "experiment": {"stop": 3.0, "step": 0.001}}
    results = cosim.run(loop, step_finished=lambda t, execution: not execution.latest("body", "on_ground"))
    data = results.data
    assert results.summary["status"] == "stopped"
    assert data["body.on_ground"][-1] and not data["body.on_ground"][:-1].any(), "the last row is the first on the ground"
    assert 0.5 < data["time"][-1] < 3.0
