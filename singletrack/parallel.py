"""Helper processes on this machine's other cores, for work that parallelises (a sweep's
points, a fit's Jacobian columns). They are spawned (a fresh interpreter: FMUs load anew)
and ignore Ctrl-C, which reaches the whole process group: the parent decides, and ends them."""

import multiprocessing
import os
import signal
from concurrent.futures import ProcessPoolExecutor


def cores() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def helper_pool(helpers: int, prepare, *arguments) -> ProcessPoolExecutor:
    """A pool of ``helpers`` processes, each running ``prepare(*arguments)`` (a module-level
    function) once when it starts."""
    return ProcessPoolExecutor(helpers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_start, initargs=(prepare, arguments))


def _start(prepare, arguments):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    prepare(*arguments)
