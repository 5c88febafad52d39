"""Our FMUs where a user takes them: in hosts nobody here wrote (ecos's C++ program) and in a
small C host of ours, each started from a clean shell (``env -i``: PATH=/usr/bin:/bin and a
HOME, nothing of our Python environment), and on a machine whose Python cannot be found."""

import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description

import cosim
from crosstool import ecos_csv, ecos_program
from fmus import FMU_NAMES
from helpers import console_script

pytestmark = pytest.mark.crosstool

PYTHON = f"{sys.version_info.major}.{sys.version_info.minor}"
HOST_SOURCE = Path(__file__).parent / "foreign" / "host.c"
#: Where the FMUs' front looks for libpython (fmus/front.c) besides the FMU's own folder.
LIBPYTHON_FOLDERS = [sysconfig.get_config_var("LIBDIR"), "/usr/local/lib", "/usr/lib/x86_64-linux-gnu",
                     "/usr/lib64", "/usr/lib"]


def clean_shell(home) -> dict:
    """The environment of a login shell: no venv, no PYTHONHOME, no LD_LIBRARY_PATH."""
    return {"PATH": "/usr/bin:/bin", "HOME": str(home)}


def ours(fmu, stop, step, start=None) -> dict:
    """Our master's rows for ``fmu`` alone, by 'unit.variable'."""
    component = {"fmu": str(fmu), **({"start": start} if start else {})}
    return cosim.run({"components": {"unit": component}, "experiment": {"stop": stop, "step": step}},
                     progress=False).data


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    """tests/foreign/host.c compiled against fmpy's FMI 2.0 headers."""
    program = tmp_path_factory.mktemp("host") / "host"
    subprocess.run(["cc", "-O1", "-Wall", "-Werror", f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-o",
                    str(program), str(HOST_SOURCE), "-ldl"], check=True, capture_output=True, text=True)
    return str(program)


def host_command(c_host, fmu, folder, stop, step, start, outputs) -> list:
    """The C host's command line for ``fmu`` unpacked into ``folder``."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    model = read_model_description(str(fmu))
    references = {v.name: v.valueReference for v in model.modelVariables}
    binary = Path(folder) / "binaries" / "linux64" / f"{model.coSimulation.modelIdentifier}.so"
    return [c_host, str(binary), (Path(folder) / "resources").as_uri(), model.guid, str(stop), str(step),
            *(f"{references[name]}={value!r}" for name, value in start.items()), "--",
            *(str(references[name]) for name in outputs)]


@pytest.mark.parametrize("name", [name for name in FMU_NAMES if name != "NXTRobot"])
def test_every_fmu_runs_in_ecos_started_from_a_clean_shell(tmp_path, fmu_dir, name):
    ecos = ecos_program(tmp_path)
    done = subprocess.run([ecos, "simulate", "--path", str(fmu_dir / f"{name}.fmu"), "--stopTime", "0.1",
                           "--stepSize", "0.01"], cwd=tmp_path, env=clean_shell(tmp_path), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-500:] + done.stderr[-500:]
    theirs = ecos_csv(tmp_path / f"{name}.csv")
    mine = ours(fmu_dir / f"{name}.fmu", 0.1, 0.01)
    rows = [np.flatnonzero(np.isclose(mine["time"], t, rtol=0, atol=1e-9))[0] for t in theirs["time"]]
    compared = [column for column in mine.dtype.names if column.startswith("unit.")]
    assert compared, "our master records the FMU's outputs"
    for column in compared:  # ecos writes six decimals
        np.testing.assert_allclose(theirs[column.replace("unit.", "instance::")], mine[column][rows],
                                   rtol=1e-6, atol=5e-7, err_msg=column)


def test_the_robot_without_a_brick_is_a_clear_error_in_ecos_not_a_signal(tmp_path, fmu_dir):
    ecos = ecos_program(tmp_path)
    done = subprocess.run([ecos, "simulate", "--path", str(fmu_dir / "NXTRobot.fmu"), "--stopTime", "0.1",
                           "--stepSize", "0.01"], cwd=tmp_path, env=clean_shell(tmp_path), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode >= 0, f"ecos died of signal {-done.returncode}"
    assert "no NXT brick found" in done.stderr, "the reason reaches ecos's user (ecos shows no FMU message)"
    assert done.stderr.count("no NXT brick found") == 1, "said once, not at every step ecos takes after it"


def test_a_c_host_started_from_a_clean_shell_computes_what_our_master_does(tmp_path, fmu_dir, c_host):
    outputs = ["i", "tau", "U_applied"]
    command = host_command(c_host, fmu_dir / "DCMotor.fmu", tmp_path / "fmu", 0.2, 0.001, {"U": 6.0}, outputs)
    done = subprocess.run(command, env=clean_shell(tmp_path), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = np.array([[float(value) for value in line.split(",")] for line in done.stdout.split()])
    mine = ours(fmu_dir / "DCMotor.fmu", 0.2, 0.001, {"U": 6.0})
    assert len(rows) == 200
    np.testing.assert_allclose(rows[:, 0], mine["time"][1:], rtol=0, atol=1e-12)
    for column, name in enumerate(outputs, start=1):
        np.testing.assert_allclose(rows[:, column], mine[f"unit.{name}"][1:], rtol=1e-12, atol=0, err_msg=name)
    assert rows[0, 1] > 0.1, "the voltage set before initialisation drives a current (the shaft held)"


def without_python() -> list:
    """A command prefix that runs its command where no Python can be found: in a mount
    namespace of its own, every libpython the front looks for has /dev/null mounted over it and
    every Python installation (this one, its venv, Debian's, /usr/local's) an empty tmpfs."""
    libraries = sorted({str(path) for folder in LIBPYTHON_FOLDERS if folder
                        for path in Path(folder).glob(f"libpython{PYTHON}.so*") if path.resolve().is_file()})
    installations = sorted({folder for folder in (sys.base_prefix, sys.prefix, f"/usr/lib/python{PYTHON}",
                                                  f"/usr/local/lib/python{PYTHON}") if Path(folder).is_dir()})
    assert libraries, "a libpython to hide"
    hide = "".join(f"mount --bind /dev/null {path} && " for path in libraries) + \
        "".join(f"mount -t tmpfs none {folder} && " for folder in installations)
    return ["unshare", "-m", "sh", "-c", hide + 'exec "$@"', "hide"]


needs_root = pytest.mark.skipif(os.geteuid() != 0, reason="hiding Python takes a mount namespace: root, as in CI")


@needs_root
def test_where_no_python_can_be_found_the_fmu_says_so_and_the_host_goes_on(tmp_path, fmu_dir, c_host):
    """Instantiation fails with the reason, and no host crashes."""
    command = host_command(c_host, fmu_dir / "DCMotor.fmu", tmp_path / "fmu", 0.1, 0.01, {}, ["i"])
    shell = without_python()
    done = subprocess.run(shell + command, env=clean_shell(tmp_path), capture_output=True, text=True, timeout=120)
    assert done.returncode == 3, done.stderr
    assert f"no libpython{PYTHON}.so.1.0" in done.stderr and "libpython" + PYTHON in done.stderr.split("install")[-1]
    ecos = ecos_program(tmp_path)
    done = subprocess.run(shell + [ecos, "simulate", "--path", str(fmu_dir / "DCMotor.fmu"), "--stopTime", "0.1",
                                   "--stepSize", "0.01"], cwd=tmp_path, env=clean_shell(tmp_path),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode >= 0, f"ecos died of signal {-done.returncode}"
    assert f"no libpython{PYTHON}.so.1.0" in done.stderr


LIBCOSIM_RUN = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimSlave import CosimLocalSlave
log_output_level(CosimLogLevel.WARNING)
execution = CosimExecution.from_step_size(step_size=10_000_000)
execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=sys.argv[1], instance_name="robot"))
print("ran:", execution.simulate_until(target_time=100_000_000), flush=True)
"""


def test_the_robot_without_a_brick_leaves_its_reason_in_libcosim_s_log(tmp_path, fmu_dir):
    """libcosim gives up on an FMU's error in initialisation by ending the whole process
    (SIGABRT, its own choice): the reason is in its log and in its last words."""
    done = subprocess.run([sys.executable, "-c", LIBCOSIM_RUN, str(fmu_dir / "NXTRobot.fmu")], cwd=tmp_path,
                          env=clean_shell(tmp_path), capture_output=True, text=True, timeout=120)
    said = done.stdout + done.stderr
    assert "[FMI status=error" in said and "no NXT brick found" in said, said[-800:]
    assert "ran: True" not in said


@pytest.fixture(scope="module")
def standalone_dir(tmp_path_factory, fmu_dir):
    """``singletrack build-fmus --standalone``'s FMUs (the FMUs' sources are fmu_dir's)."""
    folder = tmp_path_factory.mktemp("standalone")
    done = subprocess.run([console_script("singletrack"), "-q", "build-fmus", "--standalone", "-o", str(folder)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return folder


@needs_root
def test_standalone_fmus_run_where_no_python_is_installed(tmp_path, standalone_dir, fmu_dir, c_host):
    """In ecos and in our C host, with every Python hidden: the numbers of our master (which
    runs the ordinary FMUs), and the robot's clear error (its nxt-python is in it too)."""
    hidden = without_python()
    ecos = ecos_program(tmp_path)
    for name in ("DCMotor", "ReactionWheelBody", "GyroSensor", "NXTRobot"):
        done = subprocess.run(hidden + [ecos, "simulate", "--path", str(standalone_dir / f"{name}.fmu"), "--stopTime",
                                        "0.1", "--stepSize", "0.01"], cwd=tmp_path, env=clean_shell(tmp_path),
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stdout[-500:] + done.stderr[-500:]
        if name == "NXTRobot":
            assert "no NXT brick found" in done.stderr, done.stderr[-500:]
            continue
        assert "did not start" not in done.stderr and "no libpython" not in done.stderr, done.stderr[-500:]
        theirs, mine = ecos_csv(tmp_path / f"{name}.csv"), ours(fmu_dir / f"{name}.fmu", 0.1, 0.01)
        for column in (c for c in mine.dtype.names if c.startswith("unit.")):
            np.testing.assert_allclose(theirs[column.replace("unit.", "instance::")], mine[column][:len(theirs["time"])],
                                       rtol=1e-6, atol=5e-7, err_msg=f"{name} {column}")
    outputs = ["i", "tau", "U_applied"]
    command = host_command(c_host, standalone_dir / "DCMotor.fmu", tmp_path / "fmu", 0.2, 0.001, {"U": 6.0}, outputs)
    done = subprocess.run(hidden + command, env=clean_shell(tmp_path), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = np.array([[float(value) for value in line.split(",")] for line in done.stdout.split()])
    mine = ours(fmu_dir / "DCMotor.fmu", 0.2, 0.001, {"U": 6.0})
    for column, name in enumerate(outputs, start=1):
        np.testing.assert_allclose(rows[:, column], mine[f"unit.{name}"][1:], rtol=1e-12, atol=0, err_msg=name)


def test_a_standalone_fmu_carries_its_runtime_within_the_size_budget(standalone_dir):
    for fmu in sorted(standalone_dir.glob("*.fmu")):
        assert fmu.stat().st_size < 10e6, f"{fmu.name}: {fmu.stat().st_size / 1e6:.1f} MB"  # measured 5.3 to 5.5 MB
        with zipfile.ZipFile(fmu) as archive:
            names = set(archive.namelist())
            modes = {info.filename: info.external_attr >> 16 for info in archive.infolist()}
        assert {f"binaries/linux64/libpython{PYTHON}.so.1.0", f"binaries/linux64/lib/python{PYTHON.replace('.', '')}.zip"} <= names
        assert all(mode & 0o111 for name, mode in modes.items() if name.endswith(".so")), "executable binaries"


def test_the_standalone_robot_carries_every_backend_s_standard_library(tmp_path, standalone_dir):
    """The brick's USB and device-file links take paths a run without a brick does not (ctypes
    for libusb, glob and tty): the carried standard library alone imports all of them."""
    with zipfile.ZipFile(standalone_dir / "NXTRobot.fmu") as archive:
        archive.extractall(tmp_path)
    script = ("import sys; sys.path.insert(0, sys.argv[1]); "
              "import usb.backend.libusb1, nxt.backend.usb, nxt.backend.devfile, nxt.backend.socket; "
              "print(sys.modules['ctypes'].__file__)")
    done = subprocess.run([sys.executable, "-S", "-c", script, str(tmp_path / "resources")],
                          env={"PYTHONHOME": str(tmp_path / "binaries" / "linux64")}, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr[-500:]
    assert done.stdout.strip().startswith(str(tmp_path / "binaries" / "linux64" / f"lib/python{PYTHON.replace('.', '')}.zip"))
