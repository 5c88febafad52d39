"""Shared fixtures: the FMUs are built once per test session into a temporary folder."""

import shutil
import sys
from pathlib import Path

import pytest

from cosim.slave import FmuSlave
from fmus.build import build_all


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


@pytest.fixture
def load(fmu_dir):
    """``load(name, **start_values)``: an initialised FMU instance, closed after the test."""
    instances = []

    def _load(name, **start_values):
        slave = FmuSlave(fmu_dir / f"{name}.fmu").initialize(start_values=start_values)
        instances.append(slave)
        return slave

    yield _load
    for slave in instances:
        slave.close()


def run(slave, step, count, outputs, inputs=None):
    """Step ``count`` times, returning the times and a row of ``outputs`` per communication point
    (the start included). ``inputs`` is a dict set before every step, or a function of time."""
    times, rows = [slave.time], [slave.get_many(outputs)]
    for _ in range(count):
        if inputs:
            slave.set(inputs(slave.time) if callable(inputs) else inputs)
        slave.step(step)
        times.append(slave.time)
        rows.append(slave.get_many(outputs))
    return times, rows


def console_script(name):
    """Path of an installed command, preferring the one beside this interpreter."""
    beside = Path(sys.executable).with_name(name)
    return str(beside) if beside.exists() else shutil.which(name)


@pytest.fixture(scope="session")
def lowpass_fmu(tmp_path_factory):
    """The C test FMU, compiled with gcc against fmpy's FMI 2.0 headers."""
    sys.path.insert(0, str(Path(__file__).parent / "foreign"))
    from build import build_lowpass
    return build_lowpass(tmp_path_factory.mktemp("lowpass"))


def write_scenario(folder, text, name="scenario.yaml"):
    """A scenario file in ``folder`` from YAML text."""
    path = Path(folder) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def cosim_root():
    """The checkout's root (scenarios/ lives there)."""
    return Path(__file__).resolve().parent.parent
