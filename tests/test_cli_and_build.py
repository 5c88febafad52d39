"""The `singletrack` command (build-fmus, fmus, simulate) and rebuilding on source change."""

import subprocess
import sys
from pathlib import Path

import pytest
from fmpy.util import read_csv

from helpers import console_script
from fmus import FMU_NAMES, build


def singletrack(*args, cwd=None):
    return subprocess.run([console_script("singletrack"), *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def assert_one_line_error(result, *fragments):
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0]


def test_build_fmus_writes_all_six(tmp_path):
    result = singletrack("build-fmus", "-o", tmp_path)
    assert result.returncode == 0, result.stderr
    assert sorted(p.stem for p in tmp_path.glob("*.fmu")) == sorted(FMU_NAMES)


def test_build_fmus_into_a_folder_that_cannot_exist(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert_one_line_error(singletrack("build-fmus", "-o", blocker / "fmus"), "cannot create", "-o")


def test_fmus_lists_variables_with_units():
    result = singletrack("fmus", "ReactionWheelBody")
    assert result.returncode == 0, result.stderr
    assert "phi_B" in result.stdout and "kg.m2" in result.stdout and "0.04" in result.stdout
    everything = singletrack("fmus")
    assert all(name in everything.stdout for name in FMU_NAMES)


def test_fmus_with_an_unknown_name():
    assert_one_line_error(singletrack("fmus", "Bogus"), "unknown FMU 'Bogus'", "DCMotor")


def test_simulate_writes_csv_and_plot(tmp_path):
    result = singletrack("simulate", "ReactionWheelBody", "--set", "phi_B=0.0873", "--stop-time", "0.5",
                         "-o", tmp_path)
    assert result.returncode == 0, result.stderr
    data = read_csv(tmp_path / "result.csv")
    assert len(data) == 501 and data["phi_B"][0] == pytest.approx(0.0873)
    assert data["phi_B"][-1] > 0.2, "the open-loop body falls"
    assert (tmp_path / "result.png").stat().st_size > 10_000


@pytest.mark.parametrize("setting, fragments", [
    ("R=0", ["DCMotor.fmu", "parameter R = 0.0 Ohm is out of range", "> 0"]),
    ("Rr=1", ["no variable 'Rr'", "did you mean R"]),
    ("R=abc", ["'abc' is not a Real value"]),
])
def test_simulate_with_bad_settings(tmp_path, setting, fragments):
    assert_one_line_error(singletrack("simulate", "DCMotor", "--set", setting, "-o", tmp_path), *fragments)


def test_run_without_plots_writes_the_results_and_imports_no_matplotlib(tmp_path):
    check = ("import sys; from singletrack.cli import main; code = main(sys.argv[1:]); "
             "assert 'matplotlib' not in sys.modules, 'matplotlib imported'; sys.exit(code)")
    result = subprocess.run([sys.executable, "-c", check, "run", "open_loop_fall", "--no-plots", "-o", str(tmp_path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "; 0 plots;" in result.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.csv", "result.rows", "summary.json"]


def test_negative_inertia_is_refused():
    assert_one_line_error(singletrack("simulate", "ReactionWheelBody", "--set", "J_W=-1"),
                          "--set J_W=-1: -1 is out of J_W's range: it must be >= 0 (its min and max)")


def test_fmu_is_rebuilt_only_when_its_source_changes(tmp_path, monkeypatch):
    first = build.build_fmu("Encoder", tmp_path)
    stamp = first.stat().st_mtime_ns
    assert build.build_fmu("Encoder", tmp_path).stat().st_mtime_ns == stamp
    monkeypatch.setattr(build, "source_hash", lambda name: "changed source")
    assert build.build_fmu("Encoder", tmp_path).stat().st_mtime_ns != stamp
    assert build._stored_hash(first) == "changed source"


def test_an_fmu_built_after_one_ran_in_the_process_has_its_binaries(tmp_path):
    """A pythonfmu FMU run in a process puts its own pythonfmu (without the binaries) and its
    modules in sys.modules; a build afterwards still uses the installed pythonfmu, and the
    FMU's modules are back in place after it. A fresh process: pythonfmu not yet imported."""
    script = f"""
import sys, zipfile
import cosim
from fmus.build import build_fmu
cosim.run({{"components": {{"m": {{"fmu": "Encoder"}}}}, "experiment": {{"stop": 0.01, "step": 0.001}}}})
assert "resources" in sys.modules["pythonfmu"].__file__, "the FMU's own pythonfmu is loaded"
built = build_fmu("Encoder", {str(tmp_path)!r}, force=True)
assert "binaries/linux64/Encoder.so" in zipfile.ZipFile(built).namelist(), "the binary is in the FMU"
assert "resources" in sys.modules["pythonfmu"].__file__, "the FMU's modules are back"
run = cosim.run({{"components": {{"e": {{"fmu": str(built)}}}}, "experiment": {{"stop": 0.01, "step": 0.001}}}})
assert len(run.data) == 11
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_readme_fmu_reference_is_current():
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    result = singletrack("fmus", "--markdown")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() in readme, "regenerate the README's FMU reference"
