"""Observers of a run (libcosim's word): they see each recorded row or each macro step and
change nothing. The CSV written as the run goes, the rows kept in memory, a thinned copy
for the plots, the progress bar, the hardware components' step and link figures; and the
JSON summary written at the end.

An observer has ``record(t, row)`` (a recorded row: the values of the recorded variables),
``stepped(k, t, active)`` (after macro step k) and ``close()``; each is optional.
"""

import array
import json
import math
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .fmi_types import TYPES

ROWS_PER_WRITE = 1000
BACKGROUND_FROM_ROWS = 10_000  # from this many rows on, a second process formats the CSV
ROWS_PER_BLOCK = 4096


class CsvRecorder:
    """Time plus one column per recorded variable, readable by ``fmpy.util.read_csv``.

    Formatting full-precision numbers is the master's largest cost, so on long runs a
    writer process (:mod:`cosim.csv_writer`) does it on the other core: rows go to it in
    binary blocks. Either way the file grows as the run goes and is complete up to the
    last row when the run ends or fails.
    """

    def __init__(self, path: Path, columns: list, integer_columns: set, expected_rows: int):
        self.path = path
        self.rows = 0
        with path.open("w") as file:
            file.write(",".join(["time"] + columns) + "\n")
        self._width = len(columns) + 1
        self._writer = None
        self._pending = []
        if expected_rows >= BACKGROUND_FROM_ROWS:
            integers = ",".join(str(i + 1) for i, name in enumerate(columns) if name in integer_columns)
            self._writer = subprocess.Popen([sys.executable, "-m", "cosim.csv_writer", str(path),
                                             str(self._width), integers], stdin=subprocess.PIPE)
            self._block = array.array("d")
        else:
            self._file = path.open("a")

    def record(self, time_point: float, values: list):
        """One row; the values are floats and ints (FMI Integer and Boolean)."""
        self.rows += 1
        if self._writer is not None:
            self._block.append(time_point)
            self._block.extend(values)
            if len(self._block) >= ROWS_PER_BLOCK * self._width:
                self._send()
            return
        self._pending.append(repr(time_point) + "," + ",".join(map(repr, values)))
        if len(self._pending) >= ROWS_PER_WRITE:
            self._flush()

    def _send(self):
        data = self._block.tobytes()
        self._writer.stdin.write(struct.pack("<Q", len(data)) + data)
        self._block = array.array("d")

    def _flush(self):
        if self._pending:
            self._file.write("\n".join(self._pending) + "\n")
            self._pending.clear()
        self._file.flush()

    def close(self):
        """Write every row recorded so far and close the file."""
        if self._writer is None:
            self._flush()
            self._file.close()
            return
        if self._block:
            self._send()
        self._writer.stdin.close()
        if self._writer.wait() != 0:
            raise OSError(f"the CSV writer process failed writing {self.path}")


class MemoryRecorder:
    """Every recorded row, kept for :attr:`data`: what a run without a result folder returns."""

    def __init__(self, columns: list, types: list):
        self.columns, self.types = columns, types
        self.times, self.rows_kept = [], []

    @property
    def rows(self) -> int:
        return len(self.times)

    def record(self, time_point: float, values: list):
        self.times.append(time_point)
        self.rows_kept.append(values)

    def close(self):
        pass

    def data(self) -> np.ndarray:
        """The rows as a structured array, typed as ``fmpy.simulate_fmu`` types its results."""
        dtype = [("time", np.float64)] + [(name, TYPES[kind].numpy) for name, kind in zip(self.columns, self.types)]
        result = np.empty(len(self.times), dtype=dtype)
        result["time"] = self.times
        for index, name in enumerate(self.columns):
            result[name] = [row[index] for row in self.rows_kept]
        return result


class HardwareFigures:
    """For each hardware component: the wall time of its steps and the values of its link
    outputs (``LINK_OUTPUTS``) after each step, summarised as median, 95th percentile and
    maximum in ms."""

    #: Outputs of a hardware component that describe its link (name in the summary): the step's
    #: telegram time, and the time from a sensor reading to the command computed from it.
    LINK_OUTPUTS = {"round_trip": "latency", "command_delay": "command_delay"}

    def __init__(self, slaves: dict, hardware: dict):
        """``slaves``: the execution's instances (filled when it initialises); ``hardware``:
        the hardware components by name."""
        self.slaves = slaves
        self.steps = {name: [] for name in hardware}
        self.links = {name: {output: [] for output in self.LINK_OUTPUTS if output in component.variables}
                      for name, component in hardware.items()}

    def stepped(self, k: int, t: float, active: set):
        for name, durations in self.steps.items():
            if name in active:
                slave = self.slaves[name]
                durations.append(slave.last_step_seconds)
                for output, values in self.links[name].items():
                    values.append(slave.get(output))

    def summary(self) -> dict:
        figures = {}
        for name, durations in self.steps.items():
            if durations:
                figures[name] = {"steps": len(durations), **_stats("step_time", durations)}
                for output, values in self.links[name].items():
                    if values:
                        figures[name].update(_stats(self.LINK_OUTPUTS[output], values))
        return figures


def _stats(prefix, seconds):
    values = np.array(seconds) * 1000.0
    return {f"{prefix}_median_ms": float(np.median(values)), f"{prefix}_p95_ms": float(np.percentile(values, 95)),
            f"{prefix}_max_ms": float(values.max())}


class ThinnedHistory:
    """At most ``limit`` rows for plotting: when full, every other row is dropped and only
    every second new row is kept, so memory stays bounded on runs of any length."""

    def __init__(self, limit: int = 20000):
        self.limit, self.stride, self._count = limit, 1, 0
        self.times, self.rows = [], []

    def record(self, time_point, values):
        if self._count % self.stride == 0:
            self.times.append(time_point)
            self.rows.append(values)
            if len(self.rows) >= self.limit:
                self.times, self.rows = self.times[::2], self.rows[::2]
                self.stride *= 2
        self._count += 1


class Progress:
    """A one-line progress bar on a terminal, shown once a run has taken two seconds."""

    def __init__(self, total_steps: int, enabled: bool | None = None, stream=sys.stderr):
        self.total, self.stream = max(total_steps, 1), stream
        self.enabled = stream.isatty() if enabled is None else enabled
        self._started = time.perf_counter()
        self._next_draw = self._started + 2.0
        self._drawn = False

    def stepped(self, k: int, t: float, active: set):
        self.update(k + 1, t)

    def update(self, step: int, time_point: float):
        if not self.enabled:
            return
        now = time.perf_counter()
        if now < self._next_draw:
            return
        self._next_draw = now + 0.25
        fraction = step / self.total
        bar = "#" * int(30 * fraction)
        rate = (now - self._started) / max(step, 1)
        remaining = rate * (self.total - step)
        self.stream.write(f"\r[{bar:<30}] {100 * fraction:5.1f}%  t = {time_point:.3f} s  "
                          f"{remaining:5.0f} s left ")
        self.stream.flush()
        self._drawn = True

    def close(self):
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()


def write_summary(path: Path, summary: dict):
    """The run summary as JSON (non-finite numbers written as null)."""
    path.write_text(json.dumps(_finite(summary), indent=2) + "\n")


def _finite(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value
