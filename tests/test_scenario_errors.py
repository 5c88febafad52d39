"""Bad scenarios are refused before anything runs, with one line naming file, line, key, fix."""

import subprocess

import pytest

from helpers import console_script, write_scenario
from cosim.scenario import ScenarioError, load_scenario
from cosim.system import build_system

BASE = """components:
  motor:
    fmu: DCMotor
  body:
    fmu: ReactionWheelBody
connections:
  - motor.tau -> body.tau
  - body.omega_rel -> motor.omega
experiment: {stop: 1.0, step: 0.001}
"""


def refuse(tmp_path, text, *fragments, files=None):
    for name, content in (files or {}).items():
        (tmp_path / name).write_text(content)
    path = write_scenario(tmp_path, text)
    with pytest.raises(ScenarioError) as caught:
        build_system(load_scenario(path))
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(str(path)) or str(tmp_path) in message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_not_yaml(tmp_path):
    refuse(tmp_path, "components: [unclosed\n", "scenario.yaml:", "not valid YAML")


def test_not_a_mapping(tmp_path):
    refuse(tmp_path, "- just\n- a list\n", "a scenario is a YAML mapping")


def test_missing_experiment(tmp_path):
    refuse(tmp_path, BASE.replace("experiment: {stop: 1.0, step: 0.001}\n", ""), "missing key 'experiment'")


def test_missing_step(tmp_path):
    refuse(tmp_path, BASE.replace("step: 0.001", "stop2: 1"), "scenario.yaml:9", "experiment")


def test_unknown_top_level_key(tmp_path):
    refuse(tmp_path, BASE + "solver: cvode\n", "unknown key 'solver'", "allowed:")


def test_duplicate_key(tmp_path):
    refuse(tmp_path, BASE + "experiment: {stop: 2.0, step: 0.001}\n", "scenario.yaml:10", "given twice")


def test_unknown_fmu(tmp_path):
    refuse(tmp_path, BASE.replace("fmu: DCMotor", "fmu: DCMotr"), "scenario.yaml:2", "components.motor.fmu",
           "unknown FMU 'DCMotr'", "DCMotor")


def test_unknown_component_in_connection(tmp_path):
    refuse(tmp_path, BASE.replace("- motor.tau -> body.tau", "- motr.tau -> body.tau"),
           "scenario.yaml:7", "connections[0]", "no component 'motr'", "did you mean motor?")


def test_unknown_variable(tmp_path):
    refuse(tmp_path, BASE.replace("- motor.tau -> body.tau", "- motor.torque -> body.tau"),
           "connections[0]", "has no variable 'torque'")


def test_output_to_output(tmp_path):
    refuse(tmp_path, BASE.replace("- motor.tau -> body.tau", "- motor.tau -> body.phi_B"),
           "connections[0]", "body.phi_B is an output, not an input")


def test_input_fed_twice(tmp_path):
    refuse(tmp_path, BASE.replace("connections:\n", "connections:\n  - {from: motor.i, to: body.tau, gain: 0.5}\n"),
           "connections[1]", "body.tau is fed already by motor.i")


def test_unit_mismatch(tmp_path):
    refuse(tmp_path, BASE.replace("- motor.tau -> body.tau", "- motor.i -> body.tau"),
           "units of different dimensions (A -> N.m)", "gain/offset")


def test_start_value_of_the_wrong_type(tmp_path):
    refuse(tmp_path, BASE.replace("fmu: ReactionWheelBody", "fmu: ReactionWheelBody\n    start: {phi_B: true}"),
           "scenario.yaml:6", "components.body.start.phi_B", "True is not a Real value")


def test_real_output_into_integer_input(tmp_path, lowpass_fmu):
    text = BASE.replace("connections:\n", "connections:\n  - motor.i -> filter.enable\n") \
        .replace("components:\n", f"components:\n  filter:\n    fmu: {lowpass_fmu}\n")
    refuse(tmp_path, text, "a Real output cannot feed an Integer input")


@pytest.mark.parametrize("experiment, fragments", [
    ("{stop: 1.0, step: 0}", ["experiment.step", "0 must be > 0"]),
    ("{stop: 1.0, step: -0.001}", ["-0.001 must be > 0"]),
    ("{start: 1.0, stop: 1.0, step: 0.001}", ["experiment.stop", "must be after start"]),
    ("{stop: 1.0, step: 0.003}", ["not a whole number of 0.003 s steps"]),
])
def test_bad_experiment(tmp_path, experiment, fragments):
    refuse(tmp_path, BASE.replace("{stop: 1.0, step: 0.001}", experiment), *fragments)


def test_step_multiple_not_whole(tmp_path):
    refuse(tmp_path, BASE.replace("fmu: DCMotor", "fmu: DCMotor\n    step_multiple: 2.5"),
           "components.motor.step_multiple", "2.5 must be a whole number")


def test_missing_include(tmp_path):
    refuse(tmp_path, "include: params/nothere.yaml\n" + BASE, "scenario.yaml:1", "include",
           "nothere.yaml does not exist")


def test_table_with_bad_columns(tmp_path):
    text = BASE + "inputs:\n  motor.U: {signal: table, file: u.csv, column: volts}\n"
    refuse(tmp_path, text, "inputs.motor.U", "no column 'volts'", "columns: time, U",
           files={"u.csv": "time,U\n0,0\n1,8\n"})


def test_table_with_text_in_it(tmp_path):
    text = BASE + "inputs:\n  motor.U: {signal: table, file: u.csv}\n"
    refuse(tmp_path, text, "u.csv:3", "is not numeric", files={"u.csv": "time,U\n0,0\n1,eight\n"})


def test_unknown_signal_kind(tmp_path):
    refuse(tmp_path, BASE + "inputs:\n  motor.U: {signal: square, amplitude: 1}\n",
           "inputs.motor.U.signal", "must be one of constant, step")


def test_signal_into_a_connected_input(tmp_path):
    refuse(tmp_path, BASE + "inputs:\n  body.tau: {signal: constant, value: 1}\n",
           "body.tau is connected already")


def test_event_on_a_fixed_parameter(tmp_path):
    refuse(tmp_path, BASE + "events:\n  - {time: 0.5, set: {motor.torque_law: 1}}\n",
           "events[0]", "parameter motor.torque_law is fixed")


def test_event_on_a_connected_input(tmp_path):
    refuse(tmp_path, BASE + "events:\n  - {time: 0.5, set: {body.tau: 1.0}}\n", "is connected or has a signal")


def test_record_of_an_unknown_variable(tmp_path):
    refuse(tmp_path, BASE + "record: {variables: [body.phi_X]}\n", "has no variable 'phi_X'", "did you mean", "phi_B")


def test_yaml_is_read_safely(tmp_path):
    """A Python tag is not executed: the safe loader refuses it."""
    marker = tmp_path / "executed"
    text = BASE.replace("fmu: DCMotor", f"fmu: !!python/object/apply:os.system ['touch {marker}']")
    refuse(tmp_path, text, "not valid YAML")
    assert not marker.exists()


def test_cli_prints_one_line_and_fails(tmp_path):
    path = write_scenario(tmp_path, BASE.replace("fmu: DCMotor", "fmu: DCMotr"))
    for command in ("run", "validate"):
        result = subprocess.run([console_script("singletrack"), command, str(path)], capture_output=True,
                                text=True, timeout=120)
        assert result.returncode == 1
        assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
        assert "unknown FMU 'DCMotr'" in result.stderr
    assert not (tmp_path / "results").exists()


def test_a_table_that_is_not_utf8(tmp_path):
    (tmp_path / "t.csv").write_bytes(b"time,value\n0,1\n1,\xff2\n")
    refuse(tmp_path, "components:\n  body: {fmu: ReactionWheelBody}\ninputs:\n"
                     "  body.tau_ext: {signal: table, file: t.csv}\nexperiment: {stop: 0.01, step: 0.001}\n",
           "scenario.yaml:4", "t.csv is not UTF-8 text (offset 17); save it as UTF-8")


def test_numbers_out_of_range_name_the_parameter_far_from_its_value(tmp_path):
    """A parameter a million times off makes the step fail: the message names it."""
    path = write_scenario(tmp_path, "components:\n  body: {fmu: ReactionWheelBody, parameters: {J_B: 1.0e-300},"
                                    " start: {phi_B: 0.3}}\nexperiment: {stop: 1.0, step: 0.001}\n")
    import cosim
    with pytest.raises(cosim.RunError, match=r"far from their physical values: J_B = 1e-300 kg.m2 \(start value 0.04\)"):
        cosim.run(path)


def test_set_refuses_an_input_a_signal_drives():
    """``--set`` on an input the scenario's signal drives would be overwritten at every step: refused."""
    from helpers import cli
    code, _, err = cli("-q", "run", "heading_step", "--set", "kinematics.v_cmd=2", "--no-plots")
    assert code == 1
    assert err.splitlines()[-1].startswith("singletrack: set kinematics.v_cmd: the scenario's signal drives this input")
