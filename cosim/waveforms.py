"""The shapes of input signals, from plain descriptions (mappings of numbers and lists, as
JSON holds them): the one definition of what a scenario's signals and events give at a
time t. The master uses it (:mod:`cosim.signals`), and so does the ScenarioSource FMU that
carries a scenario's signals and events in an SSP package (it bundles this module: no
imports from the rest of cosim here).

A description is a scenario's ``inputs`` entry with its table read into ``times`` and
``values``; and ``{"signal": "events", "start": v, "times": [...], "values": [...],
"slack": s}`` for the values events set: ``start`` before the first, each from its time on
(less ``slack``, as the master applies them).
"""

import bisect
import math

# Feedback taps of maximal-length Fibonacci LFSRs (x^n + ... + 1), by register length.
LFSR_TAPS = {3: (3, 2), 4: (4, 3), 5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4), 9: (9, 5),
             10: (10, 7), 11: (11, 9), 12: (12, 11, 10, 4), 13: (13, 12, 11, 8), 14: (14, 13, 12, 2),
             15: (15, 14), 16: (16, 15, 13, 4)}


def waveform(shape: dict):
    """The function of time (s) that ``shape`` describes."""
    kind = shape["signal"]
    offset = float(shape.get("offset", 0.0))
    if kind == "constant":
        value = float(shape["value"])
        return lambda t: value
    if kind == "step":
        switch, before, after = float(shape["time"]), float(shape["before"]), float(shape["after"])
        return lambda t: after if t >= switch - 1e-12 else before
    if kind == "ramp":
        slope, begin = float(shape["slope"]), float(shape["start_time"])
        end = float(shape.get("end_time", math.inf))
        return lambda t: offset + slope * (min(max(t, begin), end) - begin)
    if kind == "sine":
        amplitude, frequency = float(shape["amplitude"]), float(shape["frequency"])
        phase = float(shape["phase"])
        return lambda t: offset + amplitude * math.sin(2 * math.pi * frequency * t + phase)
    if kind == "chirp":
        return _chirp(float(shape["amplitude"]), float(shape["f0"]), float(shape["f1"]), float(shape["duration"]),
                      offset)
    if kind == "prbs":
        return _prbs(float(shape["amplitude"]), float(shape["bit_time"]), int(shape["order"]), int(shape["seed"]),
                     offset)
    if kind == "table":
        return _table([float(t) for t in shape["times"]], [float(v) for v in shape["values"]],
                      shape["interpolation"] == "previous")
    if kind == "events":
        return _events(shape["start"], shape["times"], shape["values"], float(shape["slack"]))
    raise ValueError(f"no signal shape '{kind}'")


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


def _prbs(amplitude, bit_time, order, seed, offset):
    """Maximal-length pseudo-random binary sequence (period 2^order - 1 bits), +-amplitude."""
    taps = LFSR_TAPS[order]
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


def _table(times, values, previous_only):
    """``values`` at ``times``, interpolated linearly (or the previous one), held outside."""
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


def _events(start, times, values, slack):
    """``start``, then each of ``values`` from its time on (less ``slack``)."""
    def events(t):
        k = bisect.bisect_right(times, t + slack)
        return values[k - 1] if k else start
    return events
