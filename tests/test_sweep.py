"""Parameter sweeps on this machine's cores and on a Dask cluster: figures against closed
forms, failures reported, finished points skipped on a re-run, bad input refused."""

import csv
import subprocess

import pytest

from helpers import console_script, scenario_file
from cosim.errors import UserError
from cosim.scenario import ScenarioError
from singletrack.sweep import grid_points, parse_figure, run_sweep, sample_points

#: One motor at rest without the driver drop, k_t = 0.5: its torque is 0.5 U / R.
MOTOR = {"components": {"motor": {"fmu": "DCMotor", "parameters": {"c3": 0.0, "k_t": 0.5, "R": 5.0},
                                  "start": {"U": 1.0, "omega": 0.0}}},
         "experiment": {"stop": 0.02, "step": 0.001},
         "record": {"variables": ["motor.tau"]}}


def test_grid_sweep_on_the_cores_matches_the_closed_form(tmp_path):
    scenario = scenario_file(tmp_path, MOTOR)
    points = grid_points(["motor.U=1,2,4", "motor.R=5,10"]) + [{"motor.U": 3.0, "motor.R": -1.0}]
    rows = run_sweep(scenario, points, parse_figure("final:motor.tau"), tmp_path / "out",
                     plot=tmp_path / "out" / "sweep.png")
    assert (tmp_path / "out" / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", "drawn by a helper"
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 6
    for row in ok:
        assert row["figure"] == pytest.approx(0.5 * row["motor.U"] / row["motor.R"], rel=1e-12)
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(failed) == 1 and "set motor.R: -1 is out of R's range: it must be >= 0" in failed[0]["error"]
    with (tmp_path / "out" / "sweep.csv").open() as handle:
        assert len(list(csv.DictReader(handle))) == 7


def test_a_dask_cluster_runs_the_points(tmp_path):
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        rows = run_sweep(scenario_file(tmp_path, MOTOR), grid_points(["motor.U=1,2"]),
                         parse_figure("final:motor.tau"), tmp_path / "out", scheduler=cluster.scheduler_address)
    assert sorted(r["figure"] for r in rows) == pytest.approx([0.5 / 5.0, 2 * 0.5 / 5.0], rel=1e-12)


def test_a_rerun_skips_finished_points(tmp_path):
    scenario = scenario_file(tmp_path, MOTOR)
    points = grid_points(["motor.U=1,2"])
    run_sweep(scenario, points, parse_figure("final:motor.tau"), tmp_path / "out", serial=True)
    again = run_sweep(scenario, points + [{"motor.U": 3.0}], parse_figure("final:motor.tau"), tmp_path / "out",
                      serial=True)
    assert len(again) == 3
    with (tmp_path / "out" / "sweep.csv").open() as handle:
        assert [float(r["motor.U"]) for r in csv.DictReader(handle)] == [1.0, 2.0, 3.0]


def test_another_figure_runs_the_points_again_and_another_sweep_is_refused(tmp_path):
    scenario = scenario_file(tmp_path, MOTOR)
    points = grid_points(["motor.U=1,2"])
    run_sweep(scenario, points, parse_figure("final:motor.tau"), tmp_path / "out", serial=True)
    peaks = run_sweep(scenario, points, parse_figure("peak:motor.tau"), tmp_path / "out", serial=True)
    assert [r["of"] for r in peaks] == ["peak:motor.tau"] * 2
    with (tmp_path / "out" / "sweep.csv").open() as handle:
        assert [r["of"] for r in csv.DictReader(handle)] == ["final:motor.tau"] * 2 + ["peak:motor.tau"] * 2
    with pytest.raises(UserError, match="holds another sweep"):
        run_sweep(scenario, grid_points(["motor.R=5"]), parse_figure("final:motor.tau"), tmp_path / "out")


def test_monte_carlo_points_repeat_with_the_seed():
    first = sample_points(20, ["motor.R=normal:5.26,0.1", "motor.k_e=uniform:0.45,0.55"], seed=3)
    assert first == sample_points(20, ["motor.R=normal:5.26,0.1", "motor.k_e=uniform:0.45,0.55"], seed=3)
    assert first != sample_points(20, ["motor.R=normal:5.26,0.1", "motor.k_e=uniform:0.45,0.55"], seed=4)
    assert all(0.45 <= p["motor.k_e"] <= 0.55 for p in first)


def test_bad_sweeps(tmp_path):
    scenario = scenario_file(tmp_path, MOTOR)
    with pytest.raises(UserError, match="the grid is empty"):
        grid_points(["motor.U="])
    with pytest.raises(ScenarioError, match="has no variable 'Rx'"):
        run_sweep(scenario, [{"motor.Rx": 1.0}], parse_figure("final:motor.tau"), tmp_path / "out")
    result = subprocess.run([console_script("singletrack"), "sweep", str(scenario), "--grid", "motor.U=1,2",
                             "--figure", "final:motor.tau", "--scheduler", "tcp://127.0.0.1:9",
                             "-o", str(tmp_path / "s")], capture_output=True, text=True, timeout=120)
    assert result.returncode == 1 and "cannot reach the Dask scheduler" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_an_interrupted_point_stops_the_sweep_and_a_failed_one_does_not():
    from cosim import RunError
    from singletrack.sweep import figure_of

    class Stopping:
        def __init__(self, interrupted):
            self.interrupted = interrupted

        def run(self, **options):
            raise RunError("interrupted at t=1 s" if self.interrupted else "body: doStep failed", None,
                           "interrupted" if self.interrupted else "failed")

    with pytest.raises(RunError, match="interrupted"):
        figure_of(Stopping(True), {"motor.U": 1.0}, parse_figure("final:motor.tau"))
    row = figure_of(Stopping(False), {"motor.U": 1.0}, parse_figure("final:motor.tau"))
    assert row["status"] == "failed" and "doStep failed" in row["error"]
