"""``singletrack`` argument errors, in process: each is refused before any FMU is built or run,
with one line on stderr."""

import signal

import pytest

import fmus.build
import singletrack.cli
from singletrack.cli import main


@pytest.fixture(autouse=True)
def no_builds_and_no_side_effects(monkeypatch, tmp_path):
    """Building an FMU fails the test; main's signal handlers are undone; results/ would land in tmp."""
    def refuse(*args, **kwargs):
        pytest.fail("an FMU was going to be built")
    for module in (fmus.build, singletrack.cli):
        monkeypatch.setattr(module, "build_all", refuse)
        monkeypatch.setattr(module, "fmu_path", refuse)
    monkeypatch.chdir(tmp_path)
    previous = {stop: signal.getsignal(stop) for stop in (signal.SIGINT, signal.SIGTERM)}
    yield
    for stop, handler in previous.items():
        signal.signal(stop, handler)


def refused(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    assert rc == 1, (out, err)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("singletrack: "), err
    assert out == ""
    return lines[0][len("singletrack: "):]


def test_design_q_of_the_wrong_size(capsys):
    assert refused(capsys, "design", "--Q", "1,2") == \
        "--Q: the weight must be 3x3 (or 3 diagonal values), not 2x2"


def test_design_q_that_is_not_numbers(capsys):
    assert refused(capsys, "design", "--Q", "1,x,3").startswith("--Q 1,x,3: write numbers")


def test_design_ragged_matrix(capsys):
    assert refused(capsys, "design", "--Q", "1 0; 0").endswith("every row needs the same number of values")


def test_design_wrong_number_of_poles(capsys):
    assert refused(capsys, "design", "--poles=-1,-2") == "--poles: give 3 poles for this 3-state model, not 2"


def test_design_unknown_model(capsys):
    assert refused(capsys, "design", "bicycle").startswith("'bicycle': give a model (reaction-wheel")


def test_design_delay_longer_than_the_period(capsys):
    message = refused(capsys, "design", "--input-delay", "0.05")
    assert message.startswith("--input-delay 0.05: the delay must be between 0 and the sample period 0.01 s")


def test_design_non_positive_sample_period(capsys):
    assert "the sample period must be positive" in refused(capsys, "design", "--sample-period", "0")


def test_design_delay_from_a_missing_run(capsys, tmp_path):
    assert refused(capsys, "design", "--input-delay-from", str(tmp_path / "nope")).startswith(
        f"--input-delay-from {tmp_path / 'nope'}: no real-time figures")


def test_run_of_a_missing_file(capsys, tmp_path):
    missing = tmp_path / "missing.yaml"
    assert refused(capsys, "run", str(missing)).startswith(f"{missing}: no such scenario file")


def test_run_set_without_a_value(capsys, tmp_path):
    assert refused(capsys, "run", str(tmp_path / "x.yaml"), "--set", "novalue") == \
        "--set novalue: write COMPONENT.VARIABLE=VALUE, e.g. --set body.phi_B=0.1"


def test_run_set_without_a_component(capsys, tmp_path):
    assert refused(capsys, "run", str(tmp_path / "x.yaml"), "--set", "phi_B=0.1").startswith(
        "--set phi_B=0.1: write COMPONENT.VARIABLE=VALUE")


@pytest.mark.parametrize("figure", ["bogus", "peak", "mean:body.phi_B", "peak:phi_B"])
def test_sweep_with_a_bad_figure(capsys, tmp_path, figure):
    message = refused(capsys, "sweep", str(tmp_path / "x.yaml"), "--grid", "body.l_2=0,0.1", "--figure", figure)
    assert message == (f"--figure {figure}: write KIND:COMPONENT.VARIABLE with KIND one of "
                       f"peak, max, min, final, rms")


def test_sweep_with_an_empty_grid(capsys, tmp_path):
    assert refused(capsys, "sweep", str(tmp_path / "x.yaml"), "--figure", "peak:body.phi_B").startswith(
        "the sweep is empty")


def test_fmus_unknown_name(capsys):
    assert refused(capsys, "fmus", "Bicycle").startswith("unknown FMU 'Bicycle'; the FMUs are DCMotor, ")


def test_roa_bad_saturation_and_gain(capsys):
    assert refused(capsys, "roa", "--saturation", "friction").startswith("--saturation friction: use one of")
    assert refused(capsys, "roa", "--gain=1,2").startswith("--gain 1,2: give 3 gains")


def test_study_bad_range(capsys):
    assert refused(capsys, "study", "wheel-position", "--l2", "0.1:0:0.01") == \
        "--l2 0.1:0:0.01: the step must be positive and STOP >= START"


def test_identify_unknown_model(capsys, tmp_path):
    assert refused(capsys, "identify", str(tmp_path / "d.csv"), "--model", "neural").startswith(
        "--model neural: use one of arx, greybox")
    assert refused(capsys, "identify", str(tmp_path / "d.csv"), "--model", "arx", "--criterion", "bic") == \
        "--criterion bic: use one of mdl, aic"
    assert not (tmp_path / "results").exists(), "refused before making a report folder"


@pytest.mark.parametrize("argv, fragment", [
    (["run", "x.yaml", "--algorithm", "euler"], "argument --algorithm: invalid choice: 'euler'"),
    (["sweep", "x.yaml"], "the following arguments are required: --figure"),
    (["design", "--sample-period", "fast"], "argument --sample-period: invalid float value: 'fast'"),
    (["bogus-command"], "invalid choice: 'bogus-command'"),
])
def test_argparse_errors_exit_with_2(capsys, argv, fragment):
    with pytest.raises(SystemExit) as caught:
        main(argv)
    assert caught.value.code == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) == 1 and errors[0].startswith("singletrack") and fragment in errors[0], err


def test_no_command_prints_the_help_and_returns_2(capsys):
    assert main([]) == 2
    assert capsys.readouterr().out.startswith("usage: singletrack")
