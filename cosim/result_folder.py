"""A run's result folder: one run at a time, and the last good result kept until a new
one is complete.

While a run lasts, the folder holds ``.running`` (locked, with the run's process id): a
second run into it is refused. The run writes into ``.partial/`` inside it. When it ends,
the files of a run completed, stopped or terminated (by an FMU asking to end) replace the
last result's in the folder; any other run's move to a subfolder named after its status
(``interrupted/``, ``failed/``, ``failed_condition/``), replacing that subfolder, and the
last good result stays as it was.
A ``.partial/`` left by a killed run becomes ``killed/`` when the next run starts.
"""

import contextlib
import fcntl
import json
import os
import shutil
from pathlib import Path

from .errors import UserError

LOCK, PARTIAL = ".running", ".partial"
RESULT_FILES = ("result.csv", "result.rows", "result.mat", "summary.json")  # and the plots the summary names
GOOD = ("completed", "stopped", "terminated")  # statuses whose files become the folder's result


class ResultFolder:
    """The folder a run was given (``path``) and where it writes meanwhile (``work``)."""

    def __init__(self, path: Path):
        self.path, self.work = path, path / PARTIAL

    def publish(self, status: str) -> Path:
        """Move the run's files to where a run of ``status`` keeps them; that place."""
        if status not in GOOD:
            return _replace_folder(self.work, self.path / status)
        summary = self.path / "summary.json"
        previous = _plots_named(summary) if summary.is_file() else []
        for name in RESULT_FILES + tuple(previous):
            (self.path / name).unlink(missing_ok=True)
        for file in self.work.iterdir():
            os.replace(file, self.path / file.name)
        self.work.rmdir()
        return self.path


@contextlib.contextmanager
def claimed(out_dir):
    """The ResultFolder of ``out_dir`` (made if need be) for this run alone; None for None."""
    if out_dir is None:
        yield None
        return
    folder = make_folder(out_dir)
    for name in RESULT_FILES:
        if (folder / name).is_dir():
            raise UserError(f"{folder / name} is a folder, where the run writes a file; move it or give "
                            f"another folder")
    lock_path = folder / LOCK
    try:
        lock = lock_path.open("a+")
    except OSError as error:
        raise UserError(f"cannot write in the result folder {folder}: {error.strerror}; "
                        f"give a folder you can write to") from None
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise UserError(f"{folder} is in use by another run (process {lock_path.read_text().strip() or '?'}); "
                            f"wait for it to end or give another folder") from None
        lock.truncate(0)
        lock.write(f"{os.getpid()}\n")
        lock.flush()
        result = ResultFolder(folder)
        try:
            if result.work.exists():  # a killed run's rows: kept, out of the way
                _replace_folder(result.work, folder / "killed")
            result.work.mkdir()
            yield result
        finally:
            if result.work.exists():  # the run ended before it could publish (a bug): keep its files
                _replace_folder(result.work, folder / "failed")
            lock_path.unlink(missing_ok=True)  # still held: a run starting now makes a new one


def make_folder(path) -> Path:
    """``path`` as a folder, made if need be; one line if it cannot be."""
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UserError(f"cannot create the result folder {folder}: {error.strerror}; "
                        f"give a folder you can write to") from None
    return folder


def _replace_folder(source: Path, target: Path) -> Path:
    shutil.rmtree(target, ignore_errors=True)
    os.replace(source, target)
    return target


def _plots_named(summary: Path) -> list:
    try:
        return list(json.loads(summary.read_text()).get("files", {}).get("plots", []))
    except (OSError, ValueError, AttributeError):
        return []
