"""Input signals for unconnected inputs: constant, step, ramp, sine, chirp, PRBS, table.

Each signal is a function of time (s); :func:`make_signal` builds one from a scenario's
``inputs`` entry, its shape defined in :mod:`cosim.waveforms`.
"""

import csv
from pathlib import Path

from .scenario import ScenarioError, SignalSpec
from .waveforms import waveform


def make_signal(spec: SignalSpec, base_dir: Path):
    """The signal ``spec`` describes, as a callable of time."""
    return waveform(shape(spec, base_dir))


def shape(spec: SignalSpec, base_dir: Path) -> dict:
    """The plain description of the signal ``spec`` (:mod:`cosim.waveforms`): its options, a
    table's values read, checked."""
    options = dict(spec.options)
    if options["signal"] == "prbs" and int(options["seed"]) >= 2 ** int(options["order"]):
        limit = 2 ** int(options["order"])
        raise ScenarioError(f"{spec.where}: seed {options['seed']} must be below 2^order = {limit}")
    if options["signal"] == "table":
        if "file" in options:
            options["times"], options["values"] = _read_table(spec, (base_dir / options.pop("file")).resolve())
        elif len(options["times"]) != len(options["values"]):
            raise ScenarioError(f"{spec.where}: {len(options['times'])} times but {len(options['values'])} values; "
                                f"give one value per time")
        times = [float(t) for t in options["times"]]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ScenarioError(f"{spec.where}: the times must increase strictly")
    return options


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
