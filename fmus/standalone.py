"""Standalone FMUs: an FMU that carries the Python it runs in, for a machine without one.

Beside the front (fmus/front.c, which looks for libpython in its own folder first) it puts
in ``binaries/linux64/``: the building Python's ``libpython3.X.so.1.0`` (stripped), the part
of the standard library that the FMUs and pythonfmu import, compiled and zipped
(``lib/python3X.zip``), and the extension modules among it (``lib/python3.X/lib-dynload/``).
The front starts the interpreter with its home in that folder. Every codec of
``encodings`` goes with it: an embedded interpreter takes its file-system encoding from the
host's locale (ASCII in a clean shell's C locale), not UTF-8 as the python program does. Which modules are needed is
found by tracing: a fresh interpreter, isolated as the front starts one, imports and runs
every FMU's class (:data:`TRACER`) and reports what it imported. The system libraries
that libpython and the extension modules name (libc, libm, libz, libbz2, liblzma, libuuid,
libffi; libssl and libcrypto for ssl) and the core's libstdc++ are expected on the host.
"""

import functools
import io
import json
import py_compile
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

from . import FMU_PACKAGES
from .binary import python_build  # the version the front is compiled for

FOLDER = "binaries/linux64"

#: Run in a fresh interpreter with the bundled packages' names (JSON) and the FMUs' resources
#: folders as arguments: imports every module of those packages, and runs each FMU's class as
#: pythonfmu does (instantiate, initialise, step, roll back), then prints the files of the
#: modules imported from the standard library, as JSON.
TRACER = """
import json, sys, sysconfig, importlib, pkgutil
from pathlib import Path
packages = json.loads(sys.argv[1])
for resources in sys.argv[2:]:
    sys.path.insert(0, resources)
    module_name = (Path(resources) / "slavemodule.txt").read_text().strip()
    module = importlib.import_module(module_name)
    from pythonfmu import Fmi2Slave
    classes = [c for c in vars(module).values() if isinstance(c, type) and issubclass(c, Fmi2Slave) and c is not Fmi2Slave]
    for package in packages:  # every submodule of a bundled package: the paths a run may not take (USB)
        if (Path(resources) / package).is_dir():
            for found in pkgutil.walk_packages([str(Path(resources) / package)], package + "."):
                try:
                    importlib.import_module(found.name)
                except ImportError:  # an optional library of its own (nxt's bluetooth: pybluez)
                    pass
    for cls in classes:
        slave = cls(instance_name="trace", resources=resources, visible=False, logger=None)
        if hasattr(slave, "server_port"):  # the robot: no brick to find, whatever runs on this machine
            slave.server_port = 1
        slave.setup_experiment(0.0, None, None)
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        if getattr(cls, "can_roll_back", True) is not False:
            state = slave._get_fmu_state()
            slave._set_fmu_state(state)
        for step in range(3):
            slave.do_step(step * 0.01, 0.01)
        slave.terminate()
    sys.path.remove(resources)
stdlib = Path(sysconfig.get_paths()["stdlib"]).resolve()
files = sorted({str(Path(m.__file__).resolve()) for m in list(sys.modules.values())
                if getattr(m, "__file__", None) and Path(m.__file__).resolve().is_relative_to(stdlib)
                and "site-packages" not in Path(m.__file__).parts})
print(json.dumps(files))
"""


class StandaloneError(Exception):
    """The building Python cannot be carried (no shared library, a tracer that fails)."""


def libpython() -> Path:
    """The building Python's shared library."""
    soname = sysconfig.get_config_var("INSTSONAME") or ""
    path = Path(sysconfig.get_config_var("LIBDIR") or "") / soname
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not path.is_file():
        raise StandaloneError(f"this Python ({sys.executable}) has no shared library to carry: build the standalone "
                              f"FMUs with a Python built with --enable-shared (pyenv: PYTHON_CONFIGURE_OPTS="
                              f"--enable-shared; Debian's python3.{sys.version_info.minor} with libpython3.X)")
    return path


def traced_modules(resources: list[Path]) -> list[Path]:
    """The standard library's files that the FMUs unpacked at ``resources`` import when run."""
    packages = sorted({package for names in FMU_PACKAGES.values() for package in names})
    done = subprocess.run([sys.executable, "-I", "-c", TRACER, json.dumps(packages), *map(str, resources)],
                          capture_output=True,
                          text=True, timeout=600)
    if done.returncode != 0:
        raise StandaloneError(f"tracing the FMUs' imports failed: {done.stderr.strip().splitlines()[-1:]}")
    return [Path(file) for file in json.loads(done.stdout)]


@functools.cache
def _runtime(fmus: tuple[Path, ...]) -> dict:
    """{archive name: bytes}: the runtime for the FMUs ``fmus`` (built alike), the same for each."""
    stdlib, python = Path(sysconfig.get_paths()["stdlib"]).resolve(), python_build()
    with tempfile.TemporaryDirectory(prefix="singletrack_trace_") as scratch:
        folders = []
        for fmu in fmus:
            folder = Path(scratch) / fmu.stem
            with zipfile.ZipFile(fmu) as archive:
                archive.extractall(folder)
            folders.append(folder / "resources")
        files = sorted(set(traced_modules(folders)) | set((stdlib / "encodings").glob("*.py")))  # any locale's
        runtime = {f"{FOLDER}/{libpython().name}": _stripped(libpython(), Path(scratch))}
        library = io.BytesIO()  # stored: the FMU's archive compresses it, and zlib is not yet there to unzip it
        with zipfile.ZipFile(library, "w", zipfile.ZIP_STORED) as zipped:
            for file in files:
                relative = file.relative_to(stdlib)
                if file.suffix == ".py":
                    compiled = Path(scratch) / "compiled.pyc"
                    py_compile.compile(str(file), cfile=str(compiled), dfile=str(relative), doraise=True)
                    zipped.write(compiled, str(relative.with_suffix(".pyc")))
                elif file.suffix == ".so":
                    runtime[f"{FOLDER}/lib/python{python['version']}/{relative}"] = _stripped(file, Path(scratch))
        runtime[f"{FOLDER}/lib/python{python['nodot']}.zip"] = library.getvalue()
    return runtime


def _stripped(library: Path, scratch: Path) -> bytes:
    """The shared ``library`` without what loading it does not need (symbols for debuggers)."""
    copy = scratch / library.name
    shutil.copyfile(library, copy)
    subprocess.run(["strip", "--strip-unneeded", str(copy)], check=True, capture_output=True)
    return copy.read_bytes()


def write(built: Path, target: Path, all_built: tuple[Path, ...], member) -> None:
    """Write ``target``: the FMU ``built`` with the runtime of ``all_built`` in its binaries
    (``member(name, like)`` makes each archive entry)."""
    runtime = _runtime(all_built)
    with zipfile.ZipFile(built) as source, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        core = next((entry for entry in source.infolist() if entry.filename.endswith("_core.so")), None)
        if core is None:
            raise StandaloneError(f"{built.name} was built without our front (no C compiler): a standalone FMU "
                                  f"needs one; install gcc")
        for entry in source.infolist():
            archive.writestr(member(entry.filename, entry), source.read(entry))
        for name, content in runtime.items():
            archive.writestr(member(name, core), content)
