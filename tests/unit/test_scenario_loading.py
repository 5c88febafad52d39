"""cosim.scenario.load_scenario from YAML files and from dicts: same result, includes, errors.

Nothing here resolves an FMU: load_scenario only reads and checks the structure."""

import math

import pytest

from helpers import write_scenario
from cosim.scenario import Mapping, ScenarioError, Sequence, as_document, load_scenario, merge

YAML = """description: a motor on a body
components:
  motor:
    fmu: DCMotor
    parameters: {R: 5.0, torque_law: 1}
    start: {U: 0.5}
  body:
    fmu: ReactionWheelBody
    step_multiple: 2
connections:
  - motor.tau -> body.tau
  - {from: body.omega_rel, to: motor.omega, gain: 2.0, offset: 0.5}
experiment: {start: 0.5, stop: 1.5, step: 0.25}
algorithm: {name: jacobi, loop_tolerance: 1.0e-8, max_iterations: 7}
inputs:
  motor.U: {signal: step, time: 1.0, after: 3.0}
events:
  - {time: 1.25, set: {body.tau_ext: 0.1}}
  - {time: 0.75, set: {motor.U: 1.0}}
record: {variables: [body.phi_B, motor.tau], decimation: 2}
plots:
  - {title: lean, signals: [body.phi_B], file: lean.png}
"""

DICT = {
    "description": "a motor on a body",
    "components": {
        "motor": {"fmu": "DCMotor", "parameters": {"R": 5.0, "torque_law": 1}, "start": {"U": 0.5}},
        "body": {"fmu": "ReactionWheelBody", "step_multiple": 2},
    },
    "connections": ["motor.tau -> body.tau",
                    {"from": "body.omega_rel", "to": "motor.omega", "gain": 2.0, "offset": 0.5}],
    "experiment": {"start": 0.5, "stop": 1.5, "step": 0.25},
    "algorithm": {"name": "jacobi", "loop_tolerance": 1e-8, "max_iterations": 7},
    "inputs": {"motor.U": {"signal": "step", "time": 1.0, "after": 3.0}},
    "events": [{"time": 1.25, "set": {"body.tau_ext": 0.1}}, {"time": 0.75, "set": {"motor.U": 1.0}}],
    "record": {"variables": ["body.phi_B", "motor.tau"], "decimation": 2},
    "plots": [{"title": "lean", "signals": ["body.phi_B"], "file": "lean.png"}],
}

SMALL = {"components": {"m": {"fmu": "X"}}, "experiment": {"stop": 1.0, "step": 0.1}}


def small(**changes):
    document = {"components": {"m": {"fmu": "X"}}, "experiment": {"stop": 1.0, "step": 0.1}}
    document.update(changes)
    return document


def refused(source, **kwargs):
    with pytest.raises(ScenarioError) as caught:
        load_scenario(source, **kwargs)
    message = str(caught.value)
    assert "\n" not in message, "one line"
    return message


def plain(scenario):
    """The Scenario's content without where it came from."""
    return {
        "description": scenario.description,
        "components": {n: (c.fmu, c.parameters, c.start, c.step_multiple) for n, c in scenario.components.items()},
        "connections": [(c.source, c.target, c.gain, c.offset) for c in scenario.connections],
        "times": (scenario.start, scenario.stop, scenario.step, scenario.steps),
        "algorithm": (scenario.algorithm, scenario.loop_tolerance, scenario.max_iterations),
        "inputs": [(s.target, s.options) for s in scenario.inputs],
        "events": [(e.time, e.values) for e in scenario.events],
        "record": (scenario.record, scenario.decimation),
        "plots": [(p.title, p.file, p.signals, p.x) for p in scenario.plots],
        "document": scenario.document,
        "overrun": scenario.overrun,
    }


def test_a_dict_loads_like_the_same_yaml_file(tmp_path):
    from_file = load_scenario(write_scenario(tmp_path, YAML, "motor_body.yaml"))
    from_dict = load_scenario(DICT, folder=tmp_path)
    assert plain(from_dict) == plain(from_file)
    assert from_file.path == (tmp_path / "motor_body.yaml").resolve() and from_dict.path is None
    assert from_file.folder == from_dict.folder == tmp_path.resolve()


def test_the_loaded_values_are_the_ones_written():
    scenario = load_scenario(DICT)
    assert list(scenario.components) == ["motor", "body"], "file order"
    assert scenario.components["motor"].parameters == {"R": 5.0, "torque_law": 1}
    assert scenario.components["body"].step_multiple == 2
    assert [(c.source, c.target, c.gain, c.offset) for c in scenario.connections] == [
        (("motor", "tau"), ("body", "tau"), 1.0, 0.0), (("body", "omega_rel"), ("motor", "omega"), 2.0, 0.5)]
    assert (scenario.start, scenario.stop, scenario.step, scenario.steps) == (0.5, 1.5, 0.25, 4)
    assert (scenario.algorithm, scenario.loop_tolerance, scenario.max_iterations) == ("jacobi", 1e-8, 7)
    assert [e.time for e in scenario.events] == [0.75, 1.25], "events sorted by time"
    assert scenario.record == [("body", "phi_B"), ("motor", "tau")] and scenario.decimation == 2
    assert scenario.origin == "scenario 'scenario'"


def test_defaults_of_a_minimal_scenario():
    scenario = load_scenario(SMALL)
    assert (scenario.start, scenario.algorithm, scenario.loop_tolerance, scenario.max_iterations) == (
        0.0, "gauss-seidel", 1e-10, 100)
    assert scenario.record is None and scenario.decimation == 1
    assert scenario.connections == [] and scenario.inputs == [] and scenario.events == []
    assert scenario.steps == 10 and scenario.overrun == "warn"


def test_overrides_replace_stop_and_algorithm():
    scenario = load_scenario(SMALL, overrides={"stop": 3.0, "algorithm": "jacobi"})
    assert (scenario.stop, scenario.steps, scenario.algorithm) == (3.0, 30, "jacobi")


def test_name_key_and_default_names(tmp_path):
    assert load_scenario(SMALL).name == "scenario"
    assert load_scenario(small(name="fast_run")).name == "fast_run"
    path = write_scenario(tmp_path, "components: {m: {fmu: X}}\nexperiment: {stop: 1, step: 0.5}\n", "my_case.yaml")
    assert load_scenario(path).name == "my_case"
    named = write_scenario(tmp_path, "name: other\ncomponents: {m: {fmu: X}}\nexperiment: {stop: 1, step: 0.5}\n",
                           "named.yaml")
    assert load_scenario(named).name == "other"


def test_includes_merge_mappings_append_lists_and_the_includer_wins(tmp_path):
    (tmp_path / "params").mkdir()
    write_scenario(tmp_path / "params", """components:
  motor: {fmu: DCMotor, parameters: {R: 1.0, L: 0.01}}
connections: [motor.tau -> body.tau]
experiment: {stop: 9.0, step: 0.5}
description: from the include
""", "base.yaml")
    text = """include: params/base.yaml
components:
  motor: {parameters: {R: 2.0}}
  body: {fmu: ReactionWheelBody}
connections: [body.omega_rel -> motor.omega]
experiment: {stop: 2.0}
"""
    from_file = load_scenario(write_scenario(tmp_path, text, "top.yaml"))
    from_dict = load_scenario({"include": ["params/base.yaml"],
                               "components": {"motor": {"parameters": {"R": 2.0}},
                                              "body": {"fmu": "ReactionWheelBody"}},
                               "connections": ["body.omega_rel -> motor.omega"],
                               "experiment": {"stop": 2.0}}, folder=tmp_path)
    for scenario in (from_file, from_dict):
        motor = scenario.components["motor"]
        assert (motor.fmu, motor.parameters) == ("DCMotor", {"R": 2.0, "L": 0.01})
        assert list(scenario.components) == ["motor", "body"]
        assert [(c.source, c.target) for c in scenario.connections] == [
            (("motor", "tau"), ("body", "tau")), (("body", "omega_rel"), ("motor", "omega"))]
        assert (scenario.stop, scenario.step) == (2.0, 0.5)
        assert scenario.description == "from the include"
        assert "include" not in scenario.document


def test_nested_includes_are_relative_to_the_including_file(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "b").mkdir()
    write_scenario(tmp_path / "a" / "b", "experiment: {stop: 1.0, step: 0.25}\n", "inner.yaml")
    write_scenario(tmp_path / "a", "include: b/inner.yaml\ncomponents: {m: {fmu: X}}\n", "middle.yaml")
    scenario = load_scenario({"include": "a/middle.yaml"}, folder=tmp_path)
    assert (scenario.stop, scenario.step, list(scenario.components)) == (1.0, 0.25, ["m"])


def test_an_include_cycle_and_a_missing_include_are_refused(tmp_path):
    write_scenario(tmp_path, "include: two.yaml\ncomponents: {m: {fmu: X}}\n", "one.yaml")
    write_scenario(tmp_path, "include: one.yaml\nexperiment: {stop: 1, step: 1}\n", "two.yaml")
    assert "includes itself; remove the cycle" in refused(tmp_path / "one.yaml")
    message = refused({**SMALL, "include": "nowhere.yaml"}, folder=tmp_path)
    assert message.startswith("include: nowhere.yaml does not exist")


def test_a_duplicate_key_names_its_file_and_line(tmp_path):
    path = write_scenario(tmp_path, "components:\n  m: {fmu: X}\nexperiment: {stop: 1, step: 1}\n"
                                    "components:\n  n: {fmu: Y}\n")
    message = refused(path)
    assert message.startswith(f"{path.resolve()}:4: components: the key is given twice")


def test_a_duplicate_key_in_an_include_names_the_included_file(tmp_path):
    write_scenario(tmp_path, "components:\n  m:\n    fmu: X\n    fmu: Y\n", "inc.yaml")
    message = refused({"include": "inc.yaml", "experiment": {"stop": 1, "step": 1}}, folder=tmp_path)
    assert message.startswith(f"{(tmp_path / 'inc.yaml').resolve()}:4: fmu: the key is given twice")


def test_errors_in_a_file_name_the_file_and_line(tmp_path):
    path = write_scenario(tmp_path, "components: {m: {fmu: X}}\nexperiment:\n  stop: 1.0\n  step: 0.3\n")
    message = refused(path)
    assert message.startswith(f"{path.resolve()}:4: experiment.step: ")
    assert "is not a whole number of 0.3 s steps" in message


@pytest.mark.parametrize("document, expected", [
    ({"experiment": {"stop": 1.0, "step": 0.1}}, "scenario: missing key 'components'"),
    ({"components": {"m": {"fmu": "X"}}, "experiment": {"stop": 1.0}}, "experiment: missing key 'step'"),
    ({**SMALL, "solver": "cvode"}, "scenario: unknown key 'solver'; allowed: algorithm, components"),
    ({"components": {"m": {"fmu": "X", "fmux": 1}}, "experiment": {"stop": 1.0, "step": 0.1}},
     "components.m: unknown key 'fmux'; allowed: fmu, parameters, start, step_multiple"),
    ({"components": {"m": {"fmu": "X"}}, "experiment": {"stop": "ten", "step": 0.1}},
     "experiment.stop: 'ten' must be number"),
    ({"components": {"m": {"fmu": "X", "step_multiple": 1.5}}, "experiment": {"stop": 1.0, "step": 0.1}},
     "components.m.step_multiple: 1.5 must be a whole number"),
    ({"components": {"m": {"fmu": "X"}}, "experiment": {"stop": 1.0, "step": 0.3}},
     "experiment.step: 1.0 s is not a whole number of 0.3 s steps"),
    ({"components": {"m": {"fmu": "X"}}, "experiment": {"start": 2.0, "stop": 1.0, "step": 0.1}},
     "experiment.stop: stop 1.0 must be after start 2.0"),
    ({"components": {"m": {"fmu": "X"}}, "experiment": {"start": 1.0, "stop": 1.0, "step": 0.1}},
     "experiment.stop: stop 1.0 must be after start 1.0"),
    ({"components": {"m": {"fmu": "X"}}, "experiment": {"stop": 1.0, "step": 0}},
     "experiment.step: 0 must be > 0"),
    ({**SMALL, "algorithm": "euler"}, "algorithm.name: 'euler' must be one of gauss-seidel, jacobi"),
    ({**SMALL, "inputs": {"m.U": {"signal": "constant", "value": 1, "offset": 2}}},
     "inputs.m.U: unknown key 'offset'; allowed: signal, value"),
    ({**SMALL, "components": {}}, "components: must not be empty"),
])
def test_a_bad_dict_names_the_key_path(document, expected):
    assert refused(document).startswith(expected)


def test_a_step_that_divides_the_span_within_rounding_is_accepted():
    scenario = load_scenario(small(experiment={"start": 0.1, "stop": 0.7, "step": 0.1}))
    assert scenario.steps == 6  # 0.6 / 0.1 = 5.999999999999999 in floating point


def test_a_missing_file_is_refused(tmp_path):
    message = refused(tmp_path / "absent.yaml")
    assert message.startswith(f"{tmp_path / 'absent.yaml'}: no such scenario file")


def test_as_document_converts_numpy_scalars_and_tuples():
    import numpy as np
    tree = as_document({"a": np.float64(0.5), "b": (np.int64(2), 3), "c": {"d": True}})
    assert isinstance(tree, Mapping) and isinstance(tree["b"], Sequence) and isinstance(tree["c"], Mapping)
    assert tree == {"a": 0.5, "b": [2, 3], "c": {"d": True}}
    assert type(tree["a"]) is float and type(tree["b"][0]) is int


def test_merge_semantics():
    base = as_document({"m": {"x": 1, "y": {"p": 1}}, "l": [1, 2], "s": "base", "r": {"k": 1}})
    over = as_document({"m": {"y": {"q": 2}, "z": 3}, "l": [3], "s": "over", "r": 5, "new": [0]})
    merged = merge(base, over)
    assert merged == {"m": {"x": 1, "y": {"p": 1, "q": 2}, "z": 3}, "l": [1, 2, 3], "s": "over", "r": 5,
                      "new": [0]}
    assert list(merged) == ["m", "l", "s", "r", "new"], "the base's key order, new keys after"
    assert base == {"m": {"x": 1, "y": {"p": 1}}, "l": [1, 2], "s": "base", "r": {"k": 1}}, "inputs unchanged"
    assert merge(as_document({"a": 1}), as_document([1])) == [1], "a list replaces a mapping"
    assert merge(1, 2) == 2 and math.isnan(merge(0, float("nan")))


@pytest.mark.parametrize("document, key", [
    (small(name="my run"), "name"),
    (small(plots=[{"signals": ["m.y"], "file": "lean.jpg"}]), "file"),
    ({"components": {"1st": {"fmu": "X"}}, "experiment": {"stop": 1.0, "step": 0.1}}, "components"),
])
def test_a_pattern_error_outside_variable_paths_gives_the_right_fix(document, key):
    message = refused(document)
    assert key in message.split(":")[0]
    assert "component.variable" not in message
