"""The FMPy-shaped run: ``output=``, ``input=`` (a structured array, a DataFrame or a CSV
file), ``step_finished=``, ``result.mat``; and the command's options for them."""

import numpy as np
import pandas
import pytest
import scipy.io
from fmpy.util import read_csv

import cosim
from cosim.errors import UserError
from helpers import cli, cosim_root, scenario_file

STEP = 0.01
TIMES = np.array([0.0, 0.2, 0.2 + 1e-6, 0.55, 0.8])  # uneven, one change almost a step


def _body(fmu_dir, **more):
    return {"components": {"body": {"fmu": str(fmu_dir / "ReactionWheelBody.fmu"), "start": {"phi_B": 0.1}}},
            "experiment": {"stop": 1.0, "step": STEP}, **more}


def _table():
    """tau_ext (a continuous Real input), held (a discrete Boolean input), g (a tunable parameter)."""
    return np.array(list(zip(TIMES, [0.0, 0.3, -0.2, 0.1, 0.4], [True, True, False, True, False],
                             [9.81, 9.81, 5.0, 5.0, 2.0])),
                    dtype=[("time", float), ("body.tau_ext", float), ("body.held", bool), ("body.g", float)])


def _held(times, values, at):
    """The row's value in force at each of ``at``: the last row at or before it, the first before all."""
    return values[np.maximum(np.searchsorted(times, at, side="right") - 1, 0)]


def test_an_input_table_drives_reals_linearly_and_the_rest_by_hold(fmu_dir):
    table = _table()
    results = cosim.run(_body(fmu_dir), input=table, output=["body.tau_ext", "body.held", "body.g", "body.phi_B"])
    data = results.data
    assert data.dtype.names == ("time", "body.tau_ext", "body.held", "body.g", "body.phi_B")
    t = data["time"]
    assert np.allclose(data["body.tau_ext"], np.interp(t, TIMES, table["body.tau_ext"]), rtol=0, atol=1e-12)
    assert np.array_equal(data["body.held"], _held(TIMES, table["body.held"], t))
    assert np.array_equal(data["body.g"], _held(TIMES, table["body.g"], t))
    held = data["body.held"]
    assert held[:20].all() and np.ptp(data["body.phi_B"][:20]) == 0.0, "held on the stand, the body does not move"
    assert np.ptp(data["body.phi_B"][~held]) > 1e-3, "let go, it moves"
    assert results.summary["input_columns"] == ["body.tau_ext", "body.held", "body.g"]


def test_the_input_takes_the_values_fmpys_input_interpolates(fmu_dir):
    """fmpy's own Input.interpolate at each communication point: linear for the Real, the
    value from a row's time on for the discrete ones (fmpy's after_event; without it fmpy
    sets, at a row's own time, the value before, as the README says)."""
    from fmpy.simulation import Input
    table = _table()
    data = cosim.run(_body(fmu_dir), input=table, output=["body.tau_ext", "body.held", "body.g"]).data
    for t, tau_ext, held, g in data[["time", "body.tau_ext", "body.held", "body.g"]]:
        assert Input.interpolate(t, TIMES, table["body.tau_ext"][None, :])[0][0] == pytest.approx(tau_ext, abs=1e-12)
        discrete = np.stack([table["body.held"].astype(float), table["body.g"]])
        assert list(Input.interpolate(t, TIMES, discrete, discrete=True, after_event=True)[0]) == [held, g]
    at_row = 55  # t = 0.55 s: the time of the row where held turns true
    assert TIMES[3] == pytest.approx(data["time"][at_row])
    before, _ = Input.interpolate(TIMES[3], TIMES, table["body.held"][None, :].astype(float), discrete=True)
    assert before[0] == 0.0 and data["body.held"][at_row], "fmpy without after_event: the value before the row"


def test_a_dataframe_drives_the_run_as_the_structured_array_does(fmu_dir):
    as_array = cosim.run(_body(fmu_dir), input=_table()).data
    as_frame = cosim.run(_body(fmu_dir), input=pandas.DataFrame(_table())).data
    assert np.array_equal(as_array, as_frame)


def test_an_input_replaces_the_scenarios_signal_on_that_input(fmu_dir):
    scenario = _body(fmu_dir, inputs={"body.tau_ext": {"signal": "constant", "value": 5.0}})
    table = np.array([(0.0, 0.0), (1.0, 1.0)], dtype=[("time", float), ("body.tau_ext", float)])
    data = cosim.run(scenario, input=table, output=["body.tau_ext"]).data
    assert np.allclose(data["body.tau_ext"], data["time"], atol=1e-12)


def test_output_records_those_columns_and_draws_only_plots_of_them(fmu_dir, tmp_path):
    scenario = _body(fmu_dir, plots=[{"title": "lean", "file": "lean.png", "signals": ["body.phi_B"]},
                                     {"title": "wheel", "file": "wheel.png", "signals": ["body.omega_W"]}])
    results = cosim.run(scenario, tmp_path, output=["body.phi_B", "body.tau"])
    assert read_csv(results.csv).dtype.names == ("time", "body.phi_B", "body.tau")
    assert results.summary["files"]["plots"] == ["lean.png"]


@pytest.mark.parametrize("output, said", [
    (["body.phix"], "output body.phix: component body has no variable 'phix'; did you mean body.phi_W, body.phi_B?"),
    (["bdy.phi_B"], "output bdy.phi_B: no component 'bdy'")])
def test_an_output_that_does_not_exist_is_one_line(fmu_dir, output, said):
    with pytest.raises(UserError) as error:
        cosim.run(_body(fmu_dir), output=output)
    assert str(error.value).startswith(said)


@pytest.mark.parametrize("table, said", [
    (np.array([(0.0, 1.0)], dtype=[("t", float), ("body.tau_ext", float)]), "no 'time' column"),
    (np.array([(0.0, 1.0), (0.0, 2.0)], dtype=[("time", float), ("body.tau_ext", float)]),
     "input: row 2: time 0 s does not follow 0 s"),
    (np.array([(0.0, 1.0)], dtype=[("time", float), ("body.phi_B", float)]),
     "input: column body.phi_B: body.phi_B is a continuous output"),
    (np.array([(0.0, 1.0)], dtype=[("time", float), ("body.ground_contact", float)]),
     "is a fixed parameter"),
    ([(0.0, 1.0)], "give a structured numpy array or a pandas DataFrame"),
    (np.array([(0.0, 1.0), (0.5, np.nan)], dtype=[("time", float), ("body.tau_ext", float)]),
     "input: row 2: column body.tau_ext holds nan; give finite numbers"),
    (np.array([(0.0, "a")], dtype=[("time", float), ("body.tau_ext", "U1")]),
     "input: column body.tau_ext does not hold numbers")])
def test_a_bad_input_table_is_one_line(fmu_dir, table, said):
    with pytest.raises(UserError) as error:
        cosim.run(_body(fmu_dir), input=table)
    assert said in str(error.value)


def test_an_input_on_what_the_scenarios_events_set_is_refused(fmu_dir):
    scenario = _body(fmu_dir, events=[{"time": 0.5, "set": {"body.held": True}}])
    table = np.array([(0.0, False)], dtype=[("time", float), ("body.held", bool)])
    with pytest.raises(UserError, match="input: column body.held: the scenario's events set body.held already; "
                                        "drop the column or the events"):
        cosim.run(scenario, input=table)


def test_step_finished_stops_at_that_point_and_keeps_the_rows(fmu_dir, tmp_path):
    seen = []

    def until_a_quarter(t, execution):
        seen.append(t)
        return t < 0.25 - 1e-9

    results = cosim.run(_body(fmu_dir), tmp_path, step_finished=until_a_quarter, plots=False)
    assert results.summary["status"] == "stopped"
    written = read_csv(results.csv)
    assert written["time"][-1] == pytest.approx(0.25, abs=1e-12) and len(written) == 26
    assert np.array_equal(written["body.phi_B"], results.data["body.phi_B"])
    assert seen[-1] == pytest.approx(0.25) and len(seen) == 26, "called at each point, the last one included"


def test_result_mat_holds_every_column_in_a_struct_per_component(fmu_dir, tmp_path):
    """Read back with scipy.io.loadmat; a component named time, or with a name longer than
    MATLAB's 31 characters of old, does not lose a column."""
    long_name = "the_reaction_wheel_body_of_the_single_track_robot"
    body = {"fmu": str(fmu_dir / "ReactionWheelBody.fmu")}
    scenario = {"components": {"time": {**body, "start": {"phi_B": 0.1}}, long_name: body},
                "experiment": {"stop": 0.5, "step": STEP},
                "record": {"variables": ["time.phi_B", "time.on_ground", f"{long_name}.phi_B"]}}
    results = cosim.run(scenario, tmp_path, mat=True, plots=False)
    assert results.summary["files"]["mat"] == "result.mat"
    mat = scipy.io.loadmat(tmp_path / "result.mat", squeeze_me=True, struct_as_record=False)
    data = results.data
    assert np.array_equal(mat["time"], data["time"])
    assert np.array_equal(mat["time_2"].phi_B, data["time.phi_B"])
    assert np.array_equal(mat["time_2"].on_ground, data["time.on_ground"].astype(float))
    assert np.array_equal(mat[long_name].phi_B, data[f"{long_name}.phi_B"])


def test_the_run_command_takes_an_input_file_output_variables_and_writes_mat(fmu_dir, tmp_path):
    scenario = scenario_file(tmp_path, _body(fmu_dir))
    (tmp_path / "input.csv").write_text("time,body.tau_ext,body.held\n0,0,1\n0.3,0.5,0\n1,0.5,0\n")
    code, out, err = cli("run", scenario, "-o", tmp_path / "out", "--input-file", tmp_path / "input.csv",
                         "--output-variables", "body.tau_ext", "body.held", "--mat", "--no-plots")
    assert code == 0, err
    assert f"101 rows in {tmp_path / 'out' / 'result.csv'} and {tmp_path / 'out' / 'result.mat'}" in out
    written = read_csv(tmp_path / "out" / "result.csv")
    assert written.dtype.names == ("time", "body.tau_ext", "body.held")
    assert np.allclose(written["body.tau_ext"], np.interp(written["time"], [0, 0.3, 1], [0, 0.5, 0.5]), atol=1e-12)
    assert np.array_equal(written["body.held"], written["time"] < 0.3 - 1e-9)
    mat = scipy.io.loadmat(tmp_path / "out" / "result.mat", squeeze_me=True, struct_as_record=False)
    assert np.array_equal(mat["body"].tau_ext, written["body.tau_ext"])


@pytest.mark.parametrize("text, said", [
    ("time,body.tau_ext\n0,0\n0,1\n", "input.csv:3: time 0 s does not follow 0 s; the times must increase strictly"),
    ("time,body.tau_ext\n0,0\n0.1,x\n", "input.csv:3: '0.1,x' is not 2 numbers"),
    ("time,body.tau\n0,0\n", "input.csv: column body.tau: body.tau is connected"),
    ("time\n", "input.csv: an input file needs a header row")])
def test_a_bad_input_file_is_one_line_naming_the_file_and_line(fmu_dir, tmp_path, text, said):
    scenario = dict(_body(fmu_dir))
    scenario["components"] = {**scenario["components"], "feedback": {"fmu": str(fmu_dir / "StateFeedback.fmu")}}
    scenario["connections"] = ["feedback.tau -> body.tau"]
    (tmp_path / "input.csv").write_text(text)
    code, out, err = cli("run", scenario_file(tmp_path, scenario), "-o", tmp_path / "out",
                         "--input-file", tmp_path / "input.csv")
    assert code == 1 and len(err.strip().splitlines()) == 1, err
    assert said in err and str(tmp_path / "input.csv") in err


def test_export_ssp_writes_into_the_folder_it_is_given(tmp_path):
    code, out, err = cli("export-ssp", cosim_root() / "scenarios" / "pendulum_swing.yaml", "-o", tmp_path / "packages")
    assert code == 0, err
    assert out.strip() == str(tmp_path / "packages" / "pendulum_swing.ssp")
    assert (tmp_path / "packages" / "pendulum_swing.ssp").stat().st_size > 1000
    code, out, err = cli("export-ssp", cosim_root() / "scenarios" / "pendulum_swing.yaml", "-o", tmp_path / "x.ssp")
    assert code == 1 and err.strip() == f"singletrack: -o {tmp_path / 'x.ssp'}: -o names a folder (the package is " \
                                        f"FOLDER/SCENARIO.ssp); give -o {tmp_path}"
