"""Observers of a run: the CSV written as the run goes, a thinned copy for the plots,
the progress bar and the JSON summary."""

import json
import math
import sys
import time
from pathlib import Path

ROWS_PER_WRITE = 1000


class CsvRecorder:
    """Time plus one column per recorded variable, readable by ``fmpy.util.read_csv``.

    Rows are written in blocks of a thousand, and flushed when the run ends or fails.
    """

    def __init__(self, path: Path, columns: list):
        self.path = path
        self.rows = 0
        self._file = path.open("w")
        self._file.write(",".join(["time"] + columns) + "\n")
        self._pending = []

    def record(self, time_point: float, values: list):
        self._pending.append(",".join(map(_text, [time_point] + values)))
        self.rows += 1
        if len(self._pending) >= ROWS_PER_WRITE:
            self.flush()

    def flush(self):
        if self._pending:
            self._file.write("\n".join(self._pending) + "\n")
            self._pending.clear()
        self._file.flush()

    def close(self):
        self.flush()
        self._file.close()


def _text(value):
    return repr(float(value)) if isinstance(value, float) else str(int(value))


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
