"""The repair of pythonfmu 0.7.0's Linux binary (fmus/binary.py) on the binary pythonfmu ships."""

import sys
from pathlib import Path

import pythonfmu
import pytest

from fmus.binary import PATCHED_FUNCTION, BinaryError, function_offset, repaired

ORIGINAL = (Path(pythonfmu.__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so").read_bytes()


def test_one_byte_changes_a_push_into_a_return():
    fixed = repaired(ORIGINAL)
    changed = [at for at, (old, new) in enumerate(zip(ORIGINAL, fixed)) if old != new]
    at = function_offset(ORIGINAL, PATCHED_FUNCTION)
    assert len(fixed) == len(ORIGINAL) and changed == [at + 4]
    assert fixed[at:at + 5] == bytes.fromhex("f30f1efac3")  # endbr64; ret


def test_repairing_twice_changes_nothing_more():
    once = repaired(ORIGINAL)
    assert repaired(once) == once


def test_another_build_is_refused_not_patched_blindly():
    at = function_offset(ORIGINAL, PATCHED_FUNCTION)
    other = ORIGINAL[:at + 4] + b"\x90" + ORIGINAL[at + 5:]
    with pytest.raises(BinaryError, match="does not start as in pythonfmu 0.7.0"):
        repaired(other)
    with pytest.raises(BinaryError, match="not a little-endian 64-bit ELF"):
        repaired(b"MZ" + ORIGINAL[2:])
    with pytest.raises(BinaryError, match="no exported function nowhere"):
        function_offset(ORIGINAL, "nowhere")


def test_the_robot_bundles_the_installed_nxt_python_not_a_loaded_fmu_s_copy(monkeypatch, tmp_path):
    """A process that ran an NXTRobot FMU has imported the FMU's copy of nxt from its unpacked
    folder, removed since: a build then takes the installed package, not that copy."""
    import importlib.util
    import types
    from fmus import build
    gone = tmp_path / "unpacked" / "resources" / "nxt" / "__init__.py"
    copy = types.ModuleType("nxt")
    copy.__spec__ = importlib.util.spec_from_file_location("nxt", gone, submodule_search_locations=[str(gone.parent)])
    monkeypatch.setitem(sys.modules, "nxt", copy)
    folders = build._package_folders("NXTRobot")
    assert [folder.name for folder in folders] == ["nxt", "usb"]
    assert all((folder / "__init__.py").is_file() and tmp_path not in folder.parents for folder in folders)
