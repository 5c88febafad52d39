"""Shared fixtures: the FMUs are built once per test session into a temporary folder.
Helper functions live in ``helpers.py``."""

import fcntl
import os
import sys
from pathlib import Path

import pytest

from cosim.slave import FmuSlave
from fmus.build import build_all


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """The FMUs, built once a session: in the folder all pytest-xdist workers of the session
    share (their base temp's parent), by the first worker to take the lock; the others find
    them up to date (build_all compares the sources' hash). The tests only read them."""
    shared = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = shared.parent
    with open(shared / "fmus.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        build_all(shared / "fmus")
    return shared / "fmus"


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
def lowpass_fmu(foreign_fmu):
    """The C test FMU, compiled with gcc against fmpy's FMI 2.0 headers."""
    return foreign_fmu("lowpass")


@pytest.fixture(scope="session")
def foreign_fmu(tmp_path_factory):
    """``foreign_fmu(name)``: the C test FMU ``tests/foreign/<name>.c``, compiled once a session
    with gcc against the FMI 2.0 and 3.0 headers fmpy ships."""
    sys.path.insert(0, str(Path(__file__).parent / "foreign"))
    from build import build_fmu
    folder, built = tmp_path_factory.mktemp("foreign"), {}

    def _build(name):
        if name not in built:
            built[name] = build_fmu(name, folder)
        return built[name]
    return _build
