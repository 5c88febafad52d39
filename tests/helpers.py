"""Helpers for the tests: stepping an FMU, the installed command, scenario files."""

import shutil
import sys
import time
from pathlib import Path

import yaml


def run(slave, step, count, outputs, inputs=None):
    """Step ``count`` times, returning the times and a row of ``outputs`` per communication point
    (the start included). ``inputs`` is a dict set before every step, or a function of time."""
    times, rows = [slave.time], [slave.get_many(outputs)]
    for _ in range(count):
        if inputs:
            slave.set(inputs(slave.time) if callable(inputs) else inputs)
        slave.step(step)
        times.append(slave.time)
        rows.append(slave.get_many(outputs))
    return times, rows


def wait_for(condition, seconds):
    """Whether ``condition()`` came true within ``seconds`` (looked at every 10 ms)."""
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def console_script(name):
    """Path of an installed command, preferring the one beside this interpreter."""
    beside = Path(sys.executable).with_name(name)
    return str(beside) if beside.exists() else shutil.which(name)


def write_scenario(folder, text, name="scenario.yaml"):
    """A scenario file in ``folder`` from YAML text (for the tests of a file's errors and lines)."""
    path = Path(folder) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def scenario_file(folder, scenario, name="scenario.yaml"):
    """A scenario file in ``folder`` holding the mapping ``scenario``, for a command that needs a path."""
    return write_scenario(folder, yaml.safe_dump(scenario, sort_keys=False), name)


def on_a_loaded_machine(scenario):
    """The HIL ``scenario`` (a file, its adapter named robot) with every deadline it misses let
    pass and its step never refused. A loaded test machine makes a run miss deadlines (its clock
    then lags the wall's) and the cycle timed at the start slow: the runs whose subject is not
    the loop's timing take this, so the machine's load fails none of them (the master's limit,
    5 % by default, the adapter's refusal of a step too short and the loop's timing have their
    own tests)."""
    return {"include": str(scenario), "experiment": {"max_missed_deadlines": 1.0},
            "components": {"robot": {"parameters": {"check_period": False}}}}


def cosim_root():
    """The checkout's root (scenarios/ lives there)."""
    return Path(__file__).resolve().parent.parent


def cli(*args):
    """The ``singletrack`` command run in this process: (exit code, standard output, standard
    error); the process's signal handlers as they were."""
    import contextlib
    import io
    import signal
    from singletrack.cli import main
    out, err = io.StringIO(), io.StringIO()
    handlers = {stop: signal.getsignal(stop) for stop in (signal.SIGINT, signal.SIGTERM)}
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in args])
    finally:
        for stop, handler in handlers.items():
            signal.signal(stop, handler)
    return code, out.getvalue(), err.getvalue()


def start_brick(command):
    """A simulated brick started in its own process, as a real brick is, by ``command`` (which
    asks for ``--port 0``): (the process, the port it says it serves)."""
    import re
    import subprocess
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    return process, int(re.search(r"127\.0\.0\.1:(\d+)", process.stdout.readline()).group(1))


def stop_brick(process):
    """Ctrl-C to a simulated brick's process, as its owner stops it; killed, and the test
    failed, if it has not ended within 30 s (no brick outlives its test)."""
    import signal
    import subprocess
    process.send_signal(signal.SIGINT)
    try:
        process.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        raise
