"""The on-brick watchdog: ``hil/watchdog.nxc``, compiled by nbc into ``hil/watchdog.rxe``
(``nbc -O=hil/watchdog.rxe hil/watchdog.nxc``), which the package ships. It stops the
motors when the heartbeat every motor command carries (:mod:`hil.link`) stops changing
for its ``TIMEOUT_MS``. :func:`install` uploads and starts it through nxt-python's file
and program commands (``singletrack hil watchdog``); the simulated brick runs its
behaviour once it is uploaded and started (:class:`hil.twin.WatchdogProgram`)."""

import re
import time
from pathlib import Path

from .protocol import WATCHDOG

SOURCE = Path(__file__).with_name("watchdog.nxc")
BINARY = SOURCE.with_name(WATCHDOG)
STARTING = 2.0  # s the brick may take to start or stop a program (its UI module does it)


def _timeout() -> float:
    """TIMEOUT_MS of the program's source, in s."""
    found = re.search(r"^#define\s+TIMEOUT_MS\s+(\d+)", SOURCE.read_text(), re.MULTILINE)
    return int(found.group(1)) / 1000.0


TIMEOUT = _timeout()  # s without a new heartbeat after which the watchdog stops the motors


class NotStarted(Exception):
    """The brick did not start (or stop) a program in time."""


def running(brick) -> str | None:
    """The program the brick runs (None: none)."""
    import nxt.error
    try:
        return brick.get_current_program_name()
    except nxt.error.NoActiveProgramError:
        return None


def _wait_for(brick, program: str | None):
    deadline = time.monotonic() + STARTING
    while running(brick) != program:
        if time.monotonic() > deadline:
            raise NotStarted(f"the brick did not {'start' if program else 'stop'} the program within {STARTING:g} s")
        time.sleep(0.05)


def install(brick) -> str | None:
    """Stop what runs, upload the watchdog in place of any old one, start it and see it run;
    the program stopped for it (None: none ran)."""
    import nxt.error
    program = BINARY.read_bytes()
    stopped = running(brick)
    if stopped is not None:
        brick.stop_program()
        _wait_for(brick, None)
    try:
        brick.file_delete(WATCHDOG)
    except nxt.error.FileNotFoundError:
        pass
    with brick.open_file(WATCHDOG, "wb", len(program)) as file:
        file.write(program)
    brick.start_program(WATCHDOG)
    _wait_for(brick, WATCHDOG)
    return stopped
