"""Observers of a run (libcosim's word): they see each recorded row or each macro step and
change nothing. A thinned copy of the rows for the plots, the progress bar, the hardware
components' step and link figures; and the JSON summary written at the end. The recorder
of every row is :mod:`cosim.recording`'s.

An observer has ``record(row)`` (a recorded row: the time, then the recorded variables'
values; a list it must not change),
``stepped(k, t, active)`` (after macro step k) and ``close()``; each is optional.
"""

import json
import math
import sys
import time
from pathlib import Path

import numpy as np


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
        self.rows = []  # each the time, then the recorded values

    def record(self, row):
        if self._count % self.stride == 0:
            self.rows.append(row)
            if len(self.rows) >= self.limit:
                self.rows = self.rows[::2]
                self.stride *= 2
        self._count += 1


class Progress:
    """A one-line progress bar on a terminal, shown once the work has taken two seconds and
    drawn at 100 % when it closes: ``total`` macro steps of a run (``update(step, t)``
    shows the simulated time) or, with ``unit``, ``total`` things such as a sweep's runs;
    with ``total`` None, a count of them (a fit's runs, whose number nobody knows before).
    :attr:`ENABLED` (None: on a terminal) is what an instance made without ``enabled`` uses."""

    ENABLED = None  # the command's -q/--no-progress sets it False

    def __init__(self, total_steps: int | None, enabled: bool | None = None, stream=sys.stderr, unit: str | None = None):
        self.total = None if total_steps is None else max(total_steps, 1)
        self.stream, self.unit = stream, unit
        enabled = self.ENABLED if enabled is None else enabled
        self.enabled = stream.isatty() if enabled is None else enabled
        self._started = time.perf_counter()
        self._next_draw = self._started + 2.0
        self._drawn = False
        self._line_open = False  # the bar's line is not ended yet
        self._last = (0, 0.0)

    def stepped(self, k: int, t: float, active: set):
        self.update(k + 1, t)

    def update(self, step: int, time_point: float = 0.0):
        self._last = (step, time_point)
        if not self.enabled:
            return
        now = time.perf_counter()
        if now < self._next_draw:
            return
        self._next_draw = now + 0.25
        self._draw(now, step, time_point)

    def say(self, text: str):
        """A line for the reader, on standard output, below the bar when one is drawn."""
        if self._line_open:
            self.stream.write("\n")
            self.stream.flush()
            self._line_open = False
        print(text, flush=True)

    def _draw(self, now: float, step: int, time_point: float):
        self._line_open = True
        if self.total is None:
            self.stream.write(f"\r{step} {self.unit}, {now - self._started:.0f} s ")
            self.stream.flush()
            self._drawn = True
            return
        fraction = min(step / self.total, 1.0)
        bar = "#" * int(30 * fraction)
        remaining = (now - self._started) / max(step, 1) * (self.total - step)
        where = f"{step} of {self.total} {self.unit}" if self.unit else f"t = {time_point:.3f} s"
        self.stream.write(f"\r[{bar:<30}] {100 * fraction:5.1f}%  {where}  {max(remaining, 0.0):5.0f} s left ")
        self.stream.flush()
        self._drawn = True

    def close(self):
        """Draw the last state (100 % when the work is done) and end the line."""
        if self._drawn:
            self._draw(time.perf_counter(), *self._last)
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
