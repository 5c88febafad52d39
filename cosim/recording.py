"""Recording: a run's rows in binary as it goes, and the CSV made from them.

The rows (time, then one column per recorded variable, typed as ``fmpy.simulate_fmu``
types its results) are kept in blocks of :data:`ROWS_PER_BLOCK` (a real-time run's: about a
second of rows, :data:`REAL_TIME_BLOCK`, all a crash can lose): structured numpy arrays,
each made from a flat array of doubles as it fills (a double holds any FMI 2.0 Integer or
Boolean exactly).
Without a result folder the blocks stay in memory. With one they are appended to
``result.rows`` as they fill, each written by ``numpy.save`` (``numpy.load`` reads them
back one after the other; a record of hundreds of columns needs its ``max_header_size``)
and flushed: memory stays flat, the step loop formats nothing, and every full block is on
disk whatever ends the run (the last, partial one when the run closes).

``result.csv`` (readable by ``fmpy.util.read_csv``) is made from the blocks: on long runs by
a second process that follows the file as it grows, on the other core; else when the run
closes. The writer process has a session of its own, so Ctrl-C at the terminal and SIGTERM
to the run's process group do not reach it (the run stops at its next macro step and closes
the file, with an empty block as its end mark); should it die, the run writes the CSV itself. ``python -m cosim.recording FOLDER`` makes the CSV of a folder whose run
was killed before it could. On request (``record: {mat: true}``) ``result.mat`` is written
from the blocks too, for MATLAB: ``time`` and a struct per component with its columns
(:func:`write_mat`).
"""

import os
import subprocess
import sys
import time
from array import array
from pathlib import Path

import numpy as np

from .errors import UserError
from .fmi_types import fmi_type

ROWS_PER_BLOCK = 4096
REAL_TIME_BLOCK = 1.0  # s of a real-time run's rows in a block
MAX_HEADER = 1 << 24  # bytes of a block's header: numpy's 10 000 hold only about 250 columns
WRITER_FROM_ROWS = 10_000  # from this many rows on, a second process writes the CSV as the run goes
BLOCKS, CSV, MAT = "result.rows", "result.csv", "result.mat"


class RecordingError(UserError):
    """The rows could not be written (a full disk, a file system gone read-only)."""


def row_type(columns: list, types: list) -> np.dtype:
    """The structured type of a row: ``time`` and the columns, by their FMI types."""
    return np.dtype([("time", np.float64)] + [(name, fmi_type(kind).numpy) for name, kind in zip(columns, types)])


class Recorder:
    """The observer that keeps every recorded row: in memory, or in ``folder`` (the blocks
    and the CSV, see the module's docstring)."""

    def __init__(self, columns: list, types: list, folder: Path | None = None, expected_rows: int = 0,
                 mat: bool = False, rows_per_block: int = ROWS_PER_BLOCK):
        self.dtype = row_type(columns, types)
        self.folder, self.mat = folder, mat
        self._flushed = 0  # rows in full blocks
        self._width = len(self.dtype.names)
        self._pending = array("d")  # the rows of the block being filled, one after the other
        self._full = rows_per_block * self._width
        self._blocks: list = []  # the full blocks, without a folder
        self._file = self._writer = None
        self._failed = False  # writing the blocks failed: what is on disk is all there is
        self._wants_writer = folder is not None and expected_rows >= WRITER_FROM_ROWS
        if folder is not None:
            self._file = (folder / BLOCKS).open("wb")
            write_header(folder / CSV, self.dtype)

    @property
    def rows(self) -> int:
        """How many rows were recorded."""
        return self._flushed + len(self._pending) // self._width

    def record(self, row):
        """Keep ``row``: its time, then the recorded variables' values."""
        pending = self._pending
        pending.fromlist(row)  # a list, as the execution hands it (the fastest way into the array)
        if len(pending) >= self._full:
            self._flush()

    def _flush(self):
        table = np.frombuffer(self._pending, np.float64).reshape(-1, self._width)
        block = np.empty(len(table), self.dtype)
        for column, name in enumerate(self.dtype.names):
            block[name] = table[:, column]
        del table  # it holds the pending array's buffer, which may not shrink while held
        del self._pending[:]
        if self._file is None:
            self._blocks.append(block)
            self._flushed += len(block)
            return
        try:
            np.save(self._file, block)
            self._file.flush()
        except OSError as error:
            self._failed = True
            raise RecordingError(f"cannot write {self.folder / BLOCKS}: {error.strerror or error}; free some "
                                 f"space or give another folder (the {self._flushed} rows before are kept)") from None
        self._flushed += len(block)
        if self._wants_writer and self._writer is None:  # started with the first block: a run that
            self._writer = subprocess.Popen(  # fails before it records leaves no process behind
                [sys.executable, "-m", "cosim.recording", "--follow", str(self.folder)], start_new_session=True)

    def close(self):
        """Keep the rows of the last block; with a folder, end the file and finish the CSV
        (after a failed write: the CSV of the complete blocks, as far as it can be written)."""
        if self._failed:
            self._close_failed()
            return
        try:
            if self._pending:
                self._flush()
            if self._file is None or self._file.closed:
                return
            np.save(self._file, np.empty(0, self.dtype))  # the end mark
            self._file.close()
        except BaseException:
            if self._writer is not None:  # it would wait for an end mark that never comes
                self._writer.kill()
            raise
        if self._writer is None or self._writer.wait() != 0:
            write_csv(self.folder)
        if self.mat:
            write_mat(self.folder / MAT, self.data())

    def _close_failed(self):
        if self._writer is not None:
            self._writer.kill()
            self._writer.wait()
        try:
            self._file.close()
        except OSError:
            pass  # the buffer's rest cannot be written either
        try:
            write_csv(self.folder)
        except OSError:
            pass  # the CSV ends at its last whole block

    def data(self) -> np.ndarray:
        """Every row, as one structured array."""
        blocks = self._blocks if self.folder is None else read_blocks(self.folder / BLOCKS)
        return np.concatenate(blocks) if blocks else np.empty(0, self.dtype)


def read_blocks(path: Path) -> list:
    """The complete blocks of a file, up to its end mark or to where it was cut off."""
    blocks = []
    with path.open("rb") as file:
        while (block := _next_block(file)) is not None and len(block):
            blocks.append(block)
    return blocks


def _next_block(file):
    """The block at the file's position, or None (the position kept) if it is not all there yet."""
    start = file.tell()
    try:
        return np.lib.format.read_array(file, allow_pickle=False, max_header_size=MAX_HEADER)
    except (ValueError, OSError, EOFError):  # a block still being written, or cut off
        file.seek(start)
        return None


def write_header(path: Path, dtype: np.dtype):
    with path.open("w") as file:
        file.write(",".join(dtype.names) + "\n")


def append_csv(file, block: np.ndarray):
    """The block's rows as CSV lines: floats at full precision (``repr``), Integers and
    Booleans as integers. If they cannot all be written, the file is cut back to where the
    block began (it ends with a whole row)."""
    columns = [block[name].tolist() if block.dtype[name].kind == "f" else block[name].astype(np.int64).tolist()
               for name in block.dtype.names]
    file.flush()
    start = file.tell()
    try:
        file.write("".join(",".join(map(repr, row)) + "\n" for row in zip(*columns)))
        file.flush()
    except OSError:
        file.truncate(start)
        raise


def write_csv(folder: Path):
    """``result.csv`` anew from every complete block of ``result.rows``."""
    blocks = read_blocks(folder / BLOCKS)
    if not blocks:
        return
    write_header(folder / CSV, blocks[0].dtype)
    with (folder / CSV).open("a") as file:
        for block in blocks:
            append_csv(file, block)


def write_mat(path: Path, data: np.ndarray):
    """The rows as MATLAB data: ``time``, and per component a struct of its columns
    (``load('result.mat')`` gives ``time`` and ``body.phi_B``). A name that is no MATLAB
    identifier gets ``_`` for what is not a letter, digit or ``_`` (cut to MATLAB's 63
    characters); a name taken already gets a number after it."""
    from scipy.io import savemat
    names = {}  # component -> its struct's name
    structs: dict = {}
    for column in data.dtype.names[1:]:
        component, variable = column.split(".", 1)
        if component not in names:
            names[component] = _identifier(component, {"time", *names.values()})
        struct = structs.setdefault(names[component], {})
        struct[_identifier(variable, struct)] = data[column].astype(np.float64)
    savemat(path, {"time": data["time"], **structs}, oned_as="column", long_field_names=True)


def _identifier(name: str, taken) -> str:
    """``name`` as a MATLAB identifier not in ``taken``."""
    text = "".join(c if c.isalnum() or c == "_" else "_" for c in name)
    text = (text if text[:1].isalpha() else "v_" + text)[:63]
    unique, number = text, 2
    while unique in taken:
        suffix = f"_{number}"
        unique, number = text[:63 - len(suffix)] + suffix, number + 1
    return unique


def follow(folder: Path, parent: int, poll: float = 0.02):
    """The writer process: append each block to the CSV as it arrives, until the end mark,
    or until the run's process is gone (then what is complete is written)."""
    with (folder / BLOCKS).open("rb") as source, (folder / CSV).open("a") as target:
        while True:
            block = _next_block(source)
            if block is not None and len(block) == 0:
                return
            if block is not None:
                append_csv(target, block)
            elif os.getppid() != parent:  # the run's process is gone
                while (block := _next_block(source)) is not None and len(block):
                    append_csv(target, block)
                return
            else:
                time.sleep(poll)


def main(arguments=None):
    arguments = sys.argv[1:] if arguments is None else arguments
    if arguments[:1] == ["--follow"]:
        try:
            follow(Path(arguments[1]), os.getppid())
        except OSError:  # the CSV cannot be written (a full disk): the run finds out and says so
            return 1
        return 0
    if len(arguments) != 1 or not (Path(arguments[0]) / BLOCKS).is_file():
        print(f"usage: python -m cosim.recording FOLDER (a result folder with {BLOCKS})", file=sys.stderr)
        return 2
    write_csv(Path(arguments[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
