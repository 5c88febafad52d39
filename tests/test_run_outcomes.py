"""How a run ends, as a person at the terminal sees it: the exit status, the summary's
status, the rows kept when the process group gets a signal, fail_if conditions."""

import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest
from fmpy.util import read_csv

import cosim
from helpers import cli, console_script, scenario_file
from cosim.scenario import ScenarioError

LONG = {"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 3.0},
                                "parameters": {"ground_contact": False}}},
        "experiment": {"stop": 200.0, "step": 0.001}}  # 200 001 rows, every output


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_to_the_process_group_keeps_every_row_and_says_interrupted(tmp_path, stop_signal):
    """Ctrl-C at a terminal and SIGTERM from a supervisor reach the whole process group."""
    out = tmp_path / "out"
    process = subprocess.Popen([console_script("singletrack"), "run", str(scenario_file(tmp_path, LONG)),
                                "-o", str(out), "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        rows = out / ".partial" / "result.rows"  # where the run writes until it ends
        while time.monotonic() < deadline and not (rows.is_file() and rows.stat().st_size):  # a block written
            time.sleep(0.05)
        os.killpg(process.pid, stop_signal)
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    lines = [line for line in stderr.splitlines() if not line.startswith("warning:")]
    assert process.returncode == 130 and len(lines) == 1 and "interrupted at t=" in lines[0], stderr
    assert not (out / "result.csv").exists(), "an unfinished run is kept apart from the folder's result"
    summary = json.loads((out / "interrupted" / "summary.json").read_text())
    data = read_csv(str(out / "interrupted" / "result.csv"))
    assert summary["status"] == "interrupted" and 4096 <= len(data) == summary["rows"] < 200_001
    # the last row is the point the last step started from
    assert np.all(np.diff(data["time"]) > 0) and data["time"][-1] == pytest.approx(summary["simulated_time_s"] - 0.001)


def test_a_fall_fails_the_run_in_one_line(tmp_path):
    """The shipped balance scenario fails when its controller reports a fall (fail_if)."""
    result = subprocess.run([console_script("singletrack"), "run", "balance_from_5deg", "--set", "body.phi_B=0.6",
                             "--no-plots", "-o", str(tmp_path)], capture_output=True, text=True, timeout=120)
    lines = [line for line in result.stderr.splitlines() if not line.startswith("warning:")]
    assert result.returncode == 3 and len(lines) == 1, result.stderr
    assert "the robot fell" in lines[0] and "fail_if controller.fallen" in lines[0] and "t=5." in lines[0]


def test_a_condition_on_an_output_ends_the_run_at_the_first_point_where_it_holds(tmp_path):
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.2}}},
                "experiment": {"stop": 3.0, "step": 0.001}, "record": {"variables": ["body.phi_B"]},
                "fail_if": {"abs(body.phi_B) >= 0.5": "leaned past 0.5 rad"}}
    with pytest.raises(cosim.RunError, match=r"t=0\.\d+ s: leaned past 0.5 rad \(fail_if abs\(body.phi_B\) >= 0.5\)") \
            as raised:
        cosim.run(scenario, tmp_path)
    error = raised.value
    assert error.status == "failed_condition" and error.exit_status == 3
    lean = error.results.data["body.phi_B"]
    assert abs(lean[-1]) >= 0.5 > np.abs(lean[:-1]).max(), "the last row is the first past the limit"
    assert json.loads((tmp_path / "failed_condition" / "summary.json").read_text())["status"] == "failed_condition"
    assert error.results.folder == tmp_path / "failed_condition" and str(error.results.folder) in str(error)


@pytest.mark.parametrize("condition, fragment", [
    ("body.phi_B >> 2", "is not 'component.output'"),
    ("abs(body.phi_B > 2", "is not 'component.output'"),
    ("body.phi_B > nan", "is not 'component.output'"),
    ("body.J_B", "fail_if tests numeric outputs"),
    ("body.nothing", "nothing"),
])
def test_a_bad_condition_is_one_line(tmp_path, condition, fragment):
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody"}}, "experiment": {"stop": 0.01, "step": 0.001},
                "fail_if": {condition: "why"}}
    with pytest.raises(ScenarioError, match="fail_if") as raised:
        cosim.prepare(scenario).close()
    assert fragment in str(raised.value) and "\n" not in str(raised.value)


def test_a_full_disk_is_one_line_and_leaves_a_readable_csv(tmp_path, monkeypatch):
    """The second block cannot be written: the run stops there, the CSV holds the first."""
    import errno
    from cosim import recording
    from cosim.recording import ROWS_PER_BLOCK
    save, blocks = recording.np.save, []

    def filling_up(file, block, **options):
        if len(block) and blocks:
            file.write(b"\x93NUMPY")  # a block cut off where the disk filled
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        blocks.append(len(block))
        save(file, block, **options)
    monkeypatch.setattr(recording.np, "save", filling_up)
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.2}}},
                "experiment": {"stop": 9.0, "step": 0.001}}  # 9001 rows: three blocks, written by the run itself
    with pytest.raises(cosim.RunError, match=r"cannot write .*result.rows: No space left on device; free some space") \
            as raised:
        cosim.run(scenario, tmp_path, plots=False)
    assert "\n" not in str(raised.value) and raised.value.exit_status == 1
    data = read_csv(str(tmp_path / "failed" / "result.csv"))
    assert len(data) == ROWS_PER_BLOCK and data["time"][-1] == pytest.approx((ROWS_PER_BLOCK - 1) * 0.001)
    assert json.loads((tmp_path / "failed" / "summary.json").read_text())["status"] == "failed"


def test_a_csv_that_cannot_take_a_block_ends_with_the_whole_rows_before_it(tmp_path):
    import errno
    from cosim.recording import append_csv, row_type
    block = np.zeros(100, row_type(["a.x"], ["Real"]))
    block["time"] = np.arange(100) * 1e-3

    class Filling:  # the disk fills in the middle of the second block
        def __init__(self, file):
            self.file, self.calls = file, 0

        def write(self, text):
            self.calls += 1
            if self.calls > 1:
                self.file.write(text[:len(text) // 2])
                self.file.flush()
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return self.file.write(text)

        def __getattr__(self, name):
            return getattr(self.file, name)

    path = tmp_path / "result.csv"
    with path.open("w") as file:
        file.write("time,a.x\n")
        filling = Filling(file)
        append_csv(filling, block)
        with pytest.raises(OSError):
            append_csv(filling, block)
    assert len(read_csv(str(path))) == 100 and path.read_text().endswith("\n")


def test_a_second_run_into_a_folder_in_use_is_refused(tmp_path):
    """Two runs into one folder would interleave their rows in one result.csv."""
    out = tmp_path / "out"
    first = subprocess.Popen([console_script("singletrack"), "run", str(scenario_file(tmp_path, LONG)), "-o", str(out),
                              "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (out / ".partial" / "result.rows").is_file():
            time.sleep(0.05)
        second = subprocess.run([console_script("singletrack"), "run", str(scenario_file(tmp_path, LONG)), "-o",
                                 str(out), "--no-plots"], capture_output=True, text=True, timeout=60)
        assert first.poll() is None, "the first run is still going"
    finally:
        first.kill()
        first.communicate()
    lines = [line for line in second.stderr.splitlines() if not line.startswith("warning:")]
    assert second.returncode == 1 and len(lines) == 1, second.stderr
    assert f"{out} is in use by another run (process {first.pid})" in lines[0]


def test_a_failed_run_leaves_the_last_good_result_as_it_was(tmp_path):
    """The failed run's files go to failed/ (its plot too); the completed run's stay whole."""
    scenario = {"components": {"body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.2}}},
                "experiment": {"stop": 0.5, "step": 0.001}, "record": {"variables": ["body.phi_B"]},
                "plots": [{"title": "lean", "file": "lean.png", "signals": ["body.phi_B"]}]}
    good = cosim.run(scenario, tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    assert sorted(before) == ["lean.png", "result.csv", "result.rows", "summary.json"]
    with pytest.raises(cosim.RunError, match="failed_condition"):
        cosim.run({**scenario, "fail_if": {"body.phi_B > 0.21": "leaned"}}, tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before
    assert sorted(p.name for p in (tmp_path / "failed_condition").iterdir()) == sorted(before)
    again = cosim.run({**scenario, "plots": []}, tmp_path)  # a completed run replaces the last one whole
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["plot.png", "result.csv", "result.rows",
                                                                         "summary.json"]
    assert np.array_equal(again.data, good.data) and again.csv == tmp_path / "result.csv"


def test_output_places_that_cannot_take_the_results_are_one_line_before_anything_runs(tmp_path):
    scenario = scenario_file(tmp_path, {"components": {"body": {"fmu": "ReactionWheelBody"}},
                                        "experiment": {"stop": 0.01, "step": 0.001}})
    (tmp_path / "taken" / "result.csv").mkdir(parents=True)
    a_file = tmp_path / "notes.txt"
    a_file.write_text("mine\n")
    for command, expected in ((["run", scenario, "-o", tmp_path / "taken"], "result.csv is a folder"),
                              (["run", scenario, "-o", a_file], "cannot create the result folder"),
                              (["simulate", "Encoder", "-o", a_file], "cannot create the result folder"),
                              (["sweep", scenario, "--grid", "body.J_B=0.04", "--figure", "final:body.phi_B", "-o",
                                a_file], "cannot create the result folder"),
                              (["identify", a_file, "--model", "pendulum", "-o", a_file],
                               "cannot create the result folder")):
        code, _, err = cli(*command)
        lines = [line for line in err.splitlines() if not line.startswith("warning:")]
        assert code == 1 and len(lines) == 1 and expected in lines[0], err
    assert a_file.read_text() == "mine\n"
