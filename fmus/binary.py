"""Repair of pythonfmu 0.7.0's Linux binary, applied to every FMU we build: its exit, and
its link to libpython.

**Its link to libpython.** The binary calls the Python C API but does not name libpython
among the libraries it needs: it loads only into a process that has libpython already (a
Python program, fmpy), and a host that is not one (ecos, OMSimulator, a C program) crashes
at its first call. :func:`linked_to_libpython` makes it need the libpython of the Python
that builds it (found where that Python keeps it, else on the system's library path) and a
small library of ours (:data:`SHIM_SOURCE`, compiled with the system's C compiler, put beside
it) whose constructor makes libpython's symbols global: the host loads the FMU with its
symbols local, and the extension modules Python loads later (math, _struct) need them.
A host machine then needs that Python installed (libpython and its standard library).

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

import functools
import os
import shutil
import struct
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

PATCHED_FUNCTION = "finalizePythonInterpreter"
PROLOGUE = bytes.fromhex("f30f1efa55")  # endbr64; push %rbp (pythonfmu 0.7.0, linux64)
RET = b"\xc3"
SHT_DYNSYM = 11


SHIM = "libsingletrack_libpython.so"  # beside the FMU's binary
SHIM_SOURCE = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
/* Run before the FMU's code: libpython (loaded as the FMU's dependency) made global. */
__attribute__((constructor)) static void global_libpython(void) {
    dlopen(LIBPYTHON, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
}
"""


class BinaryError(Exception):
    """The binary is not the pythonfmu 0.7.0 build this module repairs."""


class NoCompiler(BinaryError):
    """No C compiler for the shim: the FMU then loads into Python hosts only."""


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


def libpython() -> tuple[str, str | None]:
    """(soname, folder) of this Python's shared library; for a Python built without one, the
    soname a distribution's libpython package installs, and no folder."""
    soname = sysconfig.get_config_var("INSTSONAME") or ""
    if sysconfig.get_config_var("Py_ENABLE_SHARED") and soname.startswith("libpython"):
        return soname, sysconfig.get_config_var("LIBDIR")
    return f"libpython{sys.version_info.major}.{sys.version_info.minor}.so.1.0", None


def linked_to_libpython(elf: bytes) -> tuple[bytes, bytes]:
    """(the binary needing libpython and the shim, the shim's binary); idempotent."""
    soname, folder = libpython()
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "fmu.so"
        path.write_bytes(elf)
        needed = _patchelf("--print-needed", path).split()
        for library in (soname, SHIM):
            if library not in needed:
                _patchelf("--add-needed", library, path)
        search = _patchelf("--print-rpath", path).strip().split(":")
        for place in ("$ORIGIN", folder):
            if place and place not in search:
                _patchelf("--add-rpath", place, path)
        return path.read_bytes(), _shim(soname)


@functools.lru_cache(maxsize=None)
def _shim(soname: str) -> bytes:
    """:data:`SHIM_SOURCE` compiled for ``soname`` (once a process: every FMU ships the same)."""
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(compiler) is None:
        raise NoCompiler(f"no C compiler ({compiler})")
    with tempfile.TemporaryDirectory() as scratch:
        source, target = Path(scratch) / "shim.c", Path(scratch) / SHIM
        source.write_text(SHIM_SOURCE)
        result = subprocess.run([compiler, "-shared", "-fPIC", "-O2", f'-DLIBPYTHON="{soname}"', "-o", str(target),
                                 str(source), "-ldl"], capture_output=True, text=True)
        if result.returncode != 0:
            raise BinaryError(f"compiling {SHIM} failed: {result.stderr.strip().splitlines()[-1:]}")
        return target.read_bytes()


def _patchelf(*arguments) -> str:
    beside_python = str(Path(sys.executable).parent)  # a venv's bin, where pip's patchelf goes
    patchelf = shutil.which("patchelf", path=os.pathsep.join([beside_python, os.environ.get("PATH", "")]))
    if patchelf is None:
        raise BinaryError("patchelf is not installed (pip install patchelf, or Debian's patchelf)")
    result = subprocess.run([patchelf, *map(str, arguments)], capture_output=True, text=True)
    if result.returncode != 0:
        raise BinaryError(f"patchelf {arguments[0]} failed: {result.stderr.strip()}")
    return result.stdout
