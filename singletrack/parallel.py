"""Helper processes on this machine's other cores, for work that parallelises (a sweep's
points, a fit's Jacobian columns). They are forked where the system can (ready in a tenth
of the time a spawned interpreter takes to import what the work needs; the callers fork
before any FMU of theirs is loaded), spawned elsewhere; each prepares its work once and
ignores Ctrl-C, which reaches the whole process group: the parent decides, and ends them."""

import multiprocessing
import multiprocessing.util
import os
import signal
from concurrent.futures import ProcessPoolExecutor

START = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"


def cores() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def helper_pool(helpers: int, prepare, *arguments) -> ProcessPoolExecutor:
    """A pool of ``helpers`` processes, started now, each running ``prepare(*arguments)`` (a
    module-level function) once (while the caller goes on); what it returns is closed when
    the process ends."""
    pool = ProcessPoolExecutor(helpers, mp_context=multiprocessing.get_context(START),
                               initializer=_start, initargs=(prepare, arguments))
    for _ in range(helpers):
        pool.submit(int)  # a task each: the pool starts its processes with the first tasks
    return pool


def _start(prepare, arguments):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    prepared = prepare(*arguments)
    multiprocessing.util.Finalize(None, prepared.close, exitpriority=0)  # a pool's process skips atexit
