"""A scenario exported to SSP is the same experiment elsewhere: its signals and events play
from a component of the package (ScenarioSource), the controllers sample themselves, our
FMUs start from the start values their copies in the package declare; run as shipped in
ecos, libcosim and fmpy, the lean angle agrees with our master's Jacobi run within the
bounds the table in the README explains (tests/ssp_crosscheck.py prints it)."""

import json
import warnings
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import cosim
from cosim.scenario import load_scenario
from cosim.ssp import INPUTS, as_played, export_ssp
from fmus.build import build_scenario_source
from helpers import scenario_file
from ssp_crosscheck import SCENARIOS, crosscheck

pytestmark = pytest.mark.crosstool


@pytest.mark.parametrize("name", ["balance_from_5deg", "identification_hanging", "heading_step", "forward_motion"])
@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_the_scenario_as_played_is_the_same_experiment_in_our_master(tmp_path, name, algorithm):
    """Signals, events on inputs and a controller's step multiple replaced by the ScenarioSource
    component and the controller's own sampling: the same numbers, bit for bit."""
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    played, left = as_played(scenario, lambda program: build_scenario_source(program, tmp_path / "inputs.fmu"))
    assert not played.inputs and all(c.step_multiple == 1 for c in played.components.values())
    assert list(played.components)[-1] == INPUTS, "last: Gauss-Seidel steps the others from the point's values"
    stop = max([event.time for event in scenario.events], default=1.8) + 0.2  # past the last event
    original = cosim.run(scenario.path, stop_time=stop, algorithm=algorithm, progress=False, plots=False)
    document = dict(played.document, algorithm=algorithm, experiment={**played.document["experiment"], "stop": stop})
    replayed = cosim.run(document, folder=played.folder, progress=False, plots=False)
    for column in original.data.dtype.names:
        assert np.array_equal(original[column], replayed[column]), column
    assert not played.events and not any(text.startswith("events") for text in left)


def test_the_export_names_what_the_package_cannot_say(tmp_path):
    """The heading's ramp and the speed, signals on inputs, play from scenario_inputs; an event
    on a parameter cannot travel, and the warning says so."""
    with pytest.warns(UserWarning, match=r"heading.ssp: other tools will not see: the gauss-seidel order \(other "
                                         r"tools choose their own\)$"):
        package = export_ssp(SCENARIOS / "heading_step.yaml", tmp_path / "heading.ssp",
                             inputs_builder=build_scenario_source)
    document = {"components": {"motor": {"fmu": "DCMotor"}}, "events": [{"time": 0.5, "set": {"motor.R": 6.0}}],
                "experiment": {"stop": 1.0, "step": 0.01}, "algorithm": "jacobi"}
    with pytest.warns(UserWarning, match=r"other tools will not see: events on motor.R$"):
        export_ssp(scenario_file(tmp_path, document), tmp_path / "motor.ssp", inputs_builder=build_scenario_source)
    with zipfile.ZipFile(package) as archive:
        (tmp_path / "inputs.fmu").write_bytes(archive.read(f"resources/{INPUTS}.fmu"))
    program = json.loads(zipfile.ZipFile(tmp_path / "inputs.fmu").read("resources/scenario_source.json"))
    assert [o["name"] for o in program["outputs"]] == ["steering_heading_ref", "kinematics_v_cmd"]
    assert validate_fmu(str(tmp_path / "inputs.fmu")) == []
    unit = next(v for v in read_model_description(tmp_path / "inputs.fmu").modelVariables
                if v.name == "kinematics_v_cmd").unit
    assert unit == "m/s", "the unit of the input it drives"


def test_an_output_s_start_value_travels_in_the_fmu_not_the_parameter_set(tmp_path):
    """libcosim takes parameter sets for parameters and inputs only: the body's initial lean
    goes into its copy's modelDescription, which our FMUs start from."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        package = export_ssp(SCENARIOS / "pendulum_swing.yaml", tmp_path / "swing.ssp",
                             inputs_builder=build_scenario_source)
    with zipfile.ZipFile(package) as archive:
        assert b'"phi_B"' not in archive.read("resources/body.ssv")
        (tmp_path / "body.fmu").write_bytes(archive.read("resources/body.fmu"))
    declared = next(v for v in read_model_description(tmp_path / "body.fmu").modelVariables if v.name == "phi_B")
    assert float(declared.start) == 3.2415926535897932  # the scenario's, not the build's
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bare = cosim.run({"components": {"body": {"fmu": str(tmp_path / "body.fmu"), "parameters": {"ground_contact": False}}},
                          "experiment": {"stop": 0.01, "step": 0.001}}, progress=False, plots=False)
    assert bare["body.phi_B"][0] == 3.2415926535897932, "the FMU starts where its modelDescription says"


@pytest.mark.parametrize("name, seconds, bounds", [
    ("pendulum_swing", 1.0, {"ecos": 5e-7, "libcosim": 1e-12, "fmpy": 1e-12}),
    ("balance_from_5deg", 5.6, {"ecos": 5e-3, "libcosim": 5e-3, "fmpy": 1e-2}),
])
def test_other_tools_run_the_package_as_shipped(tmp_path, name, seconds, bounds):
    """The lean angle within the bound the README's table explains (the balancing robot, held
    until 5 s, would be off by its whole lean, 0.087 rad, were it not released there too)."""
    row = crosscheck(name, tmp_path, seconds, tools=tuple(bounds))
    for tool, bound in bounds.items():
        assert row[tool] is not None, row[f"{tool}_error"]
        assert row[tool] <= bound, (tool, row)
    assert row["compared"] == "body.phi_B" and row["range"] > 0.01, "the robot moved"
