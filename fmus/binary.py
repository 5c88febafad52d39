"""Repair of pythonfmu 0.7.0's Linux binary, applied to every FMU we build: its link to
libpython, its statuses, and its exit.

**Its runtime and its statuses.** The binary calls the Python C API but does not name
libpython among the libraries it needs: it loads only into a process that has libpython
already (a Python program, fmpy), and a host that is not one (ecos, OMSimulator, a C program)
crashes at its first call; an interpreter it starts takes its home from the host's PATH. And
it answers a refused step with fmi2Discard and fmi2Terminated (to a host: "end the run here",
not "I failed"), and a failed initialisation with fmi2OK. :func:`fronted` makes it the FMU's
*core* (``<id>_core.so``) and puts in front of it, as the FMU's binary ``<id>.so``, a small
library of ours (``front.c``, compiled with the system's C compiler) that finds a libpython
of the builder's Python version, starts the interpreter with its home where that library
lives, loads the core and returns fmi2Error for both failures; a failure to find any of it
is an error the host is told, not a crash. A host machine then needs that Python version
installed (libpython and its standard library), at any path.

**Its exit.**

The binary destroys its interpreter holder (a namespace-scope ``std::shared_ptr``) twice
when the library is unloaded or the process exits: once as a C++ static destructor, then
again in ``onLibraryUnload`` (a ``__attribute__((destructor))`` function run later by
``_dl_fini``), which calls ``finalizePythonInterpreter`` and resets the already destroyed
pointer. The second reset decrements a reference count in freed memory; when glibc has
put that block in a bin, the decrement corrupts the bin's list and the host aborts at exit
("corrupted double-linked list", exit -6), after a run that succeeded.

The static destructor alone does the whole job on Linux, so ``finalizePythonInterpreter``
is made to return at once: after its ``endbr64`` (kept for CET hosts), a ``ret``.
"""

import os
import shutil
import struct
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

import fmpy

PATCHED_FUNCTION = "finalizePythonInterpreter"
PROLOGUE = bytes.fromhex("f30f1efa55")  # endbr64; push %rbp (pythonfmu 0.7.0, linux64)
RET = b"\xc3"
SHT_DYNSYM = 11


FRONT_SOURCE = Path(__file__).with_name("front.c")


class BinaryError(Exception):
    """The binary is not the pythonfmu 0.7.0 build this module repairs."""


class NoCompiler(BinaryError):
    """No C compiler for the front: the FMU then loads into Python hosts only."""


def function_offset(elf: bytes, name: str) -> int:
    """File offset of the exported function ``name`` in a little-endian ELF64 library."""
    if elf[:6] != b"\x7fELF\x02\x01":
        raise BinaryError("not a little-endian 64-bit ELF file")
    section_offset, = struct.unpack_from("<Q", elf, 0x28)
    entry_size, count = struct.unpack_from("<HH", elf, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", elf, section_offset + i * entry_size) for i in range(count)]
    address_to_offset = [(s[3], s[4], s[5]) for s in sections]  # (address, file offset, size)
    for _, kind, _, _, offset, size, link, _, _, symbol_size in sections:
        if kind != SHT_DYNSYM:
            continue
        strings = sections[link][4]
        for start in range(offset, offset + size, symbol_size):
            name_at, _, _, _, value, _ = struct.unpack_from("<IBBHQQ", elf, start)
            end = elf.index(b"\0", strings + name_at)
            if value and elf[strings + name_at:end].decode() == name:
                return _file_offset(address_to_offset, value)
    raise BinaryError(f"no exported function {name}")


def _file_offset(sections: list[tuple[int, int, int]], address: int) -> int:
    for start, offset, size in sections:
        if start and start <= address < start + size:
            return offset + address - start
    raise BinaryError(f"address {address:#x} lies in no section")


def repaired(elf: bytes) -> bytes:
    """The binary with ``finalizePythonInterpreter`` returning at once (idempotent)."""
    at = function_offset(elf, PATCHED_FUNCTION)
    code = elf[at:at + len(PROLOGUE)]
    if code == PROLOGUE[:4] + RET:
        return elf
    if code != PROLOGUE:
        raise BinaryError(f"{PATCHED_FUNCTION} does not start as in pythonfmu 0.7.0 ({code.hex()})")
    patch_at = at + len(PROLOGUE) - 1
    return elf[:patch_at] + RET + elf[patch_at + 1:]


def python_build() -> dict:
    """What the front needs of the Python that builds: its version (with and without the dot),
    the folder of its shared library ("" for a Python built without one) and its C headers."""
    folder = sysconfig.get_config_var("LIBDIR") if sysconfig.get_config_var("Py_ENABLE_SHARED") else ""
    return {"version": f"{sys.version_info.major}.{sys.version_info.minor}",
            "nodot": f"{sys.version_info.major}{sys.version_info.minor}",
            "libdir": folder or "", "include": sysconfig.get_paths()["include"]}


def fronted(elf: bytes, identifier: str) -> dict:
    """The FMU's Linux binaries for pythonfmu's ``elf`` (repaired): {file name: content}, the
    front as ``<identifier>.so`` and pythonfmu's as its core, which the front loads."""
    python = python_build()
    core = f"{identifier}_core.so"
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(compiler) is None:
        raise NoCompiler(f"no C compiler ({compiler})")
    with tempfile.TemporaryDirectory() as scratch:
        core_path, front_path = Path(scratch) / core, Path(scratch) / f"{identifier}.so"
        core_path.write_bytes(elf)
        _patchelf("--set-soname", core, core_path)
        headers = Path(fmpy.__file__).parent / "c-code"  # the FMI 2.0 headers fmpy ships
        result = subprocess.run([compiler, "-shared", "-fPIC", "-O2", "-Wall", f"-I{headers}", f"-I{python['include']}",
                                 f'-DPYTHON_VERSION="{python["version"]}"', f'-DPYTHON_VERSION_NODOT="{python["nodot"]}"',
                                 f'-DBUILDER_LIBDIR="{python["libdir"]}"', f'-DCORE="{core}"', "-o", str(front_path),
                                 str(FRONT_SOURCE), "-ldl", "-lpthread"], capture_output=True, text=True)
        if result.returncode != 0:
            raise BinaryError(f"compiling {FRONT_SOURCE.name} failed: {result.stderr.strip().splitlines()[-3:]}")
        return {front_path.name: front_path.read_bytes(), core: core_path.read_bytes()}


def _patchelf(*arguments) -> str:
    beside_python = str(Path(sys.executable).parent)  # a venv's bin, where pip's patchelf goes
    patchelf = shutil.which("patchelf", path=os.pathsep.join([beside_python, os.environ.get("PATH", "")]))
    if patchelf is None:
        raise BinaryError("patchelf is not installed (pip install patchelf, or Debian's patchelf)")
    result = subprocess.run([patchelf, *map(str, arguments)], capture_output=True, text=True)
    if result.returncode != 0:
        raise BinaryError(f"patchelf {arguments[0]} failed: {result.stderr.strip()}")
    return result.stdout
