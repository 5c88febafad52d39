"""Shared fixtures: the FMUs are built once per test session into a temporary folder.
Helper functions live in ``helpers.py``."""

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


@pytest.fixture(scope="session")
def lowpass_fmu(tmp_path_factory):
    """The C test FMU, compiled with gcc against fmpy's FMI 2.0 headers."""
    sys.path.insert(0, str(Path(__file__).parent / "foreign"))
    from build import build_lowpass
    return build_lowpass(tmp_path_factory.mktemp("lowpass"))
