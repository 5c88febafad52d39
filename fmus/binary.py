"""Repair of pythonfmu 0.7.0's Linux binary, applied to every FMU we build.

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

import struct

PATCHED_FUNCTION = "finalizePythonInterpreter"
PROLOGUE = bytes.fromhex("f30f1efa55")  # endbr64; push %rbp (pythonfmu 0.7.0, linux64)
RET = b"\xc3"
SHT_DYNSYM = 11


class BinaryError(Exception):
    """The binary is not the pythonfmu 0.7.0 build this module repairs."""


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
