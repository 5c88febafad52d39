"""The README as a contract: its examples are read out of it and run as written.

The scenario example (pasted into a file beside the shipped parameter sets), the fail_if
example, the Python example, the bad-input lines (each made again from a scenario with that
mistake), and the commands that name a shipped scenario: run when they take seconds, else
(a simulated hour, hardware) checked by `singletrack validate`. The two commands at the top
are what CI itself runs."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from helpers import cli, cosim_root

README = (cosim_root() / "README.md").read_text()
BLOCKS = re.findall(r"```(\w*)\n(.*?)```", README, re.S)
COMMANDS = sorted({" ".join(c.split()) for c in re.findall(r"`(singletrack (?:run|design|roa|sweep|export-ssp) [^`]+)`",
                                                           README)
                    if not re.search(r"[\[\]|]|\.\.\.|\b[A-Z]{2,}\b|^singletrack run -", c)})  # not a synopsis


def block(language: str, containing: str) -> str:
    found = [body for lang, body in BLOCKS if lang == language and containing in body]
    assert len(found) == 1, f"one {language or 'plain'} block with {containing!r} in the README"
    return found[0]


def test_ci_runs_the_readmes_test_command_at_the_locked_versions():
    command = block("", "python -m pytest").strip()
    assert "-c constraints.txt" in command
    assert command in (cosim_root() / ".ci" / "run").read_text().splitlines()


def test_the_scenario_example_runs_where_it_is_pasted(tmp_path):
    """Pasted into a file beside the shipped params/: it validates and runs."""
    shutil.copytree(cosim_root() / "scenarios" / "params", tmp_path / "params")
    path = tmp_path / "example.yaml"
    path.write_text(block("yaml", "description:"))
    code, out, err = cli("run", path, "-o", tmp_path / "out", "--no-plots", "--stop-time", "0.5")
    assert code == 0, err
    assert "501 rows" in out


def test_the_fail_if_example_is_a_valid_section(tmp_path):
    scenario = yaml.safe_load((cosim_root() / "scenarios" / "balance_from_5deg.yaml").read_text())
    scenario["fail_if"] = yaml.safe_load(block("yaml", "fail_if:"))["fail_if"]
    scenario["include"] = str(cosim_root() / "scenarios" / "params" / "robot.yaml")
    path = tmp_path / "fail.yaml"
    path.write_text(yaml.safe_dump(scenario))
    code, out, err = cli("validate", path)
    assert code == 0 and "valid" in out, err


def _python(tmp_path, containing: str) -> str:
    """What the README's Python block with ``containing`` prints, run in a scratch folder."""
    result = subprocess.run([sys.executable, "-c", block("python", containing)], capture_output=True, text=True,
                            timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_the_python_example_runs(tmp_path):
    leans = [float(line.split()[0]) for line in _python(tmp_path, "cosim.prepare").splitlines()]
    assert leans == [0.01, 0.02, 0.05]


def test_the_fmpy_shaped_example_prints_what_the_readme_says(tmp_path):
    status, stopped, unit, *columns = _python(tmp_path, "input=voltage").split(maxsplit=3)
    assert (status, unit, columns) == ("stopped", "s", ["('time', 'motor.U', 'body.omega_W')\n"])
    assert 0.1 < float(stopped) < 1.0, "stopped by step_finished after the voltage step, before the stop time"


def test_the_bad_input_lines_are_what_the_command_says(tmp_path):
    """Each line of the README's bad-input example, from the scenario with that mistake."""
    good = ("components:\n  motor:\n    fmu: DCMotor\n  body:\n    fmu: ReactionWheelBody\nconnections:\n"
            "  - motor.tau -> body.tau\n  - body.omega_rel -> motor.omega\nexperiment: {stop: 1.0, step: 0.001}\n")
    mistakes = [good.replace("  - motor.tau", "  - motr.tau"), good.replace("fmu: DCMotor", "fmu: DCMotr"),
                good.replace("step: 0.001", "step: 0"), good.replace("  - motor.tau -> body.tau\n  - body.omega_rel -> motor.omega",
                             "  - body.omega_rel -> motor.omega\n  - motor.i -> body.tau")]
    expected = block("", "singletrack: scenarios/x.yaml").strip().splitlines()
    assert len(expected) == len(mistakes)
    (tmp_path / "scenarios").mkdir()
    for text, line in zip(mistakes, expected):
        (tmp_path / "scenarios" / "x.yaml").write_text(text)
        code, _, err = cli("validate", tmp_path / "scenarios" / "x.yaml")
        said = err.strip().replace(str(tmp_path) + "/", "")
        if "..." in line:  # the README shortens the list of FMUs
            head, tail = line.split("...")
            assert said.startswith(head) and said.endswith(tail), said
        else:
            assert said == line
        assert code == 1


def test_the_commands_on_shipped_scenarios_run_or_validate(tmp_path):
    """Each command runs as written, its results into a scratch folder, except: a scenario
    with hardware or two simulated minutes is validated, and what ran already under another
    spelling (a scenario by name and by path, roa with another gain) is only parsed."""
    from singletrack.cli import _parser
    assert len(COMMANDS) >= 8, COMMANDS
    ran = set()
    for command in COMMANDS:
        words = command.split()[1:]
        scenario = next((w for w in words if w.endswith((".yaml", ".ssp"))), None)
        subject = words[0] if words[0] in ("roa", "design") else Path(scenario).stem if scenario else words[1]
        if words[0] == "export-ssp":  # -o FOLDER: the package is FOLDER/SCENARIO.ssp
            code, out, err = cli("export-ssp", cosim_root() / words[1], "-o", tmp_path / words[3])
            assert code == 0, (command, err)
            assert out.strip() == str(tmp_path / words[3] / f"{Path(words[1]).stem}.ssp")
            code, out, err = cli("run", out.strip(), "-o", tmp_path / "ssp", "--no-plots")
        elif scenario and scenario.endswith(".ssp"):
            continue  # run just above, from the package export-ssp made
        elif subject in ran:
            _parser().parse_args(words)
            continue
        elif scenario and ("hil_" in scenario or "drift_120s" in scenario):
            code, out, err = cli("validate", cosim_root() / scenario)
        else:
            words = [str(cosim_root() / w) if w.startswith("scenarios/") else w for w in words]
            if words[0] in ("run", "sweep", "design"):
                words += ["-o", str(tmp_path / "out" / words[0])]
            code, out, err = cli(*words)
        ran.add(subject)
        expected = 3 if "body.phi_B=0.6" in command else 0  # the README's own example of a fall
        assert code == expected, (command, err)


@pytest.mark.parametrize("scenario", ["identification_hanging", "balance_from_5deg", "open_loop_fall"])
def test_a_shipped_scenario_runs_by_its_name(tmp_path, scenario):
    code, out, err = cli("run", scenario, "-o", tmp_path, "--no-plots", "--stop-time", "0.1")
    assert code == 0 and "101 rows" in out, err
