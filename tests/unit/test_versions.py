"""The newest-version check's bookkeeping (.ci/versions.py) and the lock it writes."""

import importlib.util
import tomllib

from packaging.requirements import Requirement

from helpers import cosim_root

spec = importlib.util.spec_from_file_location("versions", cosim_root() / ".ci" / "versions.py")
versions = importlib.util.module_from_spec(spec)
spec.loader.exec_module(versions)


def test_pins_are_read_by_their_normalised_names():
    assert versions.pins(["# a comment", "FMPy==0.3.32", "fmu_manipulation_toolbox==2.0  # why", "-e ."]) == \
        {"fmpy": "0.3.32", "fmu-manipulation-toolbox": "2.0"}


def test_the_changes_against_the_lock_are_a_line_each(tmp_path, monkeypatch, capsys):
    lock, newest = tmp_path / "constraints.txt", tmp_path / "newest.txt"
    lock.write_text("numpy==2.4.5\nscipy==1.17.1\nzict==3.0.0\n")
    newest.write_text("numpy==2.4.6\nscipy==1.17.1\ntoolz==1.2.0\n")
    monkeypatch.setattr(versions, "LOCK", lock)
    versions.changes(newest)
    assert capsys.readouterr().out.splitlines() == [
        "numpy 2.4.5 -> 2.4.6", "toolz (not locked) -> 1.2.0", "zict 3.0.0 -> (no longer needed)"]


def test_the_lock_pins_every_dependency_we_name():
    """A dependency added to pyproject.toml without refreshing constraints.txt would install unpinned."""
    project = tomllib.loads((cosim_root() / "pyproject.toml").read_text())["project"]
    named = {versions.canonical(Requirement(r).name)
             for r in project["dependencies"] + sum(project["optional-dependencies"].values(), [])}
    assert named - versions.pins((cosim_root() / "constraints.txt").read_text().splitlines()).keys() == set()
