"""Input signals for unconnected inputs: constant, step, ramp, sine, chirp, PRBS, table.

Each signal is a function of time (s); :func:`make_signal` builds one from a scenario's
``inputs`` entry.
"""

import bisect
import csv
import math
from pathlib import Path

from .scenario import ScenarioError, SignalSpec

# Feedback taps of maximal-length Fibonacci LFSRs (x^n + ... + 1), by register length.
_LFSR_TAPS = {3: (3, 2), 4: (4, 3), 5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4), 9: (9, 5),
              10: (10, 7), 11: (11, 9), 12: (12, 11, 10, 4), 13: (13, 12, 11, 8), 14: (14, 13, 12, 2),
              15: (15, 14), 16: (16, 15, 13, 4)}


def make_signal(spec: SignalSpec, base_dir: Path):
    """The signal ``spec`` describes, as a callable of time."""
    options = spec.options
    kind = options["signal"]
    offset = float(options.get("offset", 0.0))
    if kind == "constant":
        value = float(options["value"])
        return lambda t: value
    if kind == "step":
        switch, before, after = float(options["time"]), float(options["before"]), float(options["after"])
        return lambda t: after if t >= switch - 1e-12 else before
    if kind == "ramp":
        slope, begin = float(options["slope"]), float(options["start_time"])
        end = float(options.get("end_time", math.inf))
        return lambda t: offset + slope * (min(max(t, begin), end) - begin)
    if kind == "sine":
        amplitude, frequency = float(options["amplitude"]), float(options["frequency"])
        phase = float(options["phase"])
        return lambda t: offset + amplitude * math.sin(2 * math.pi * frequency * t + phase)
    if kind == "chirp":
        return _chirp(float(options["amplitude"]), float(options["f0"]), float(options["f1"]),
                      float(options["duration"]), offset)
    if kind == "prbs":
        return _prbs(float(options["amplitude"]), float(options["bit_time"]), int(options["order"]),
                     int(options["seed"]), offset, spec)
    return _table(spec, base_dir)


def _chirp(amplitude, f0, f1, duration, offset):
    """Linear frequency sweep from f0 to f1 Hz over ``duration`` s, at f1 afterwards."""
    rate = (f1 - f0) / duration

    def chirp(t):
        if t <= duration:
            phase = 2 * math.pi * (f0 * t + 0.5 * rate * t * t)
        else:
            phase = 2 * math.pi * (f0 * duration + 0.5 * rate * duration ** 2 + f1 * (t - duration))
        return offset + amplitude * math.sin(phase)
    return chirp


def _prbs(amplitude, bit_time, order, seed, offset, spec):
    """Maximal-length pseudo-random binary sequence (period 2^order - 1 bits), +-amplitude."""
    if seed >= 2 ** order:
        raise ScenarioError(f"{spec.where}: seed {seed} must be below 2^order = {2 ** order}")
    taps = _LFSR_TAPS[order]
    bits, register = [], seed
    for _ in range(2 ** order - 1):
        bits.append(register & 1)
        feedback = 0
        for tap in taps:
            feedback ^= (register >> (order - tap)) & 1
        register = (register >> 1) | (feedback << (order - 1))

    def prbs(t):
        index = int(math.floor(t / bit_time + 1e-9)) % len(bits)
        return offset + (amplitude if bits[index] else -amplitude)
    return prbs


def _table(spec: SignalSpec, base_dir: Path):
    """Values given inline (``times``, ``values``) or by a CSV file with a header row,
    interpolated in time."""
    options = spec.options
    if "file" in options:
        times, values = _read_table(spec, (base_dir / options["file"]).resolve())
    else:
        times, values = [float(t) for t in options["times"]], [float(v) for v in options["values"]]
        if len(times) != len(values):
            raise ScenarioError(f"{spec.where}: {len(times)} times but {len(values)} values; give one "
                                f"value per time")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ScenarioError(f"{spec.where}: the times must increase strictly")
    previous_only = options["interpolation"] == "previous"

    def table(t):
        if t <= times[0]:
            return values[0]
        if t >= times[-1]:
            return values[-1]
        k = bisect.bisect_right(times, t) - 1
        if previous_only:
            return values[k]
        fraction = (t - times[k]) / (times[k + 1] - times[k])
        return values[k] + fraction * (values[k + 1] - values[k])
    return table


def _read_table(spec: SignalSpec, path: Path):
    """The time and value columns of a CSV table."""
    options = spec.options
    time_column = options["time_column"]
    try:
        with path.open(newline="") as handle:
            rows = list(csv.reader(handle))
    except OSError as error:
        raise ScenarioError(f"{spec.where}: cannot read the table {path}: {error.strerror}; "
                            f"fix file (relative to the scenario)") from None
    except UnicodeDecodeError as error:
        raise ScenarioError(f"{spec.where}: the table {path} is not UTF-8 text (offset {error.start}); "
                            f"save it as UTF-8") from None
    if len(rows) < 3:
        raise ScenarioError(f"{spec.where}: the table {path} needs a header row and at least two rows")
    header = [name.strip() for name in rows[0]]
    others = [name for name in header if name != time_column]
    column = options.get("column", others[0] if len(others) == 1 else None)
    if time_column not in header:
        raise ScenarioError(f"{spec.where}: the table {path} has no time column '{time_column}' "
                            f"(columns: {', '.join(header)}); set time_column")
    if column not in header:
        raise ScenarioError(f"{spec.where}: the table {path} has no column '{column}' "
                            f"(columns: {', '.join(header)}); set column to one of them")
    t_index, v_index = header.index(time_column), header.index(column)
    times, values = [], []
    for number, row in enumerate(rows[1:], start=2):
        try:
            times.append(float(row[t_index]))
            values.append(float(row[v_index]))
        except (ValueError, IndexError):
            raise ScenarioError(f"{spec.where}: {path}:{number}: '{','.join(row)}' is not numeric in "
                                f"columns {time_column} and {column}") from None
    if any(b <= a for a, b in zip(times, times[1:])):
        raise ScenarioError(f"{spec.where}: the time column of {path} must increase strictly")
    return times, values
