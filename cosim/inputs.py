"""Input time series for a run, as ``fmpy.simulate_fmu`` takes them: a structured array (or
a pandas DataFrame) with a ``time`` column and one column per variable, named
``component.variable``.

A column drives an unconnected input, or sets a tunable parameter, as fmpy's ``Input``
does: a continuous Real input is interpolated linearly between the rows (it becomes the
scenario's signal, replacing one the scenario gives it); every other variable (Integer,
Boolean, Enumeration, a discrete Real, a tunable parameter) holds each row's value from its
time on (it becomes events). Before the first row and after the last, the first and last
values hold.
"""

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np

from .fmi_types import kind_of
from .scenario import EventSpec, ScenarioError, SignalSpec, Where, split_path
from .system import System


def as_table(series, origin: str = "input", file_lines: bool = False) -> np.ndarray:
    """``series`` (a structured array or a DataFrame) as a structured array, its ``time``
    column strictly increasing; ScenarioError naming ``origin`` (and the row, or with
    ``file_lines`` the line of a file with a header row) if it is not one."""
    if hasattr(series, "to_records") and hasattr(series, "columns"):  # a pandas DataFrame
        series = series.to_records(index=False)
    names = getattr(getattr(series, "dtype", None), "names", None)
    if not names:
        raise ScenarioError(f"{origin}: give a structured numpy array or a pandas DataFrame with a 'time' column "
                            f"and one column per variable (component.variable)")
    if "time" not in names:
        raise ScenarioError(f"{origin}: no 'time' column (columns: {', '.join(names)}); name the time column 'time'")
    if len(names) < 2 or len(series) < 1:
        raise ScenarioError(f"{origin}: needs a 'time' column, a column per variable and at least one row")
    def place(row):
        return f"{origin}:{row + 2}" if file_lines else f"{origin}: row {row + 1}"

    for name in names:
        try:
            bad = np.flatnonzero(~np.isfinite(np.asarray(series[name], dtype=np.float64)))
        except (TypeError, ValueError):
            raise ScenarioError(f"{origin}: column {name} does not hold numbers; give numbers or Booleans") from None
        if len(bad):
            raise ScenarioError(f"{place(bad[0])}: column {name} holds {series[name][bad[0]]}; give finite numbers")
    times = np.asarray(series["time"], dtype=np.float64)
    backwards = np.flatnonzero(np.diff(times) <= 0)
    if len(backwards):
        row = backwards[0] + 1
        raise ScenarioError(f"{place(row)}: time {times[row]:g} s does not follow {times[row - 1]:g} s; "
                            f"the times must increase strictly")
    return series


def read_csv(path: Path) -> np.ndarray:
    """A CSV input file (a header row naming ``time`` and the variables, then numbers) as a
    structured array; ScenarioError naming the file and line if it is not one."""
    try:
        with Path(path).open(newline="") as handle:
            rows = list(csv.reader(handle))
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read the input file: {error.strerror}; give a CSV file") from None
    except UnicodeDecodeError as error:
        raise ScenarioError(f"{path}: not UTF-8 text (offset {error.start}); save the input file as UTF-8 CSV") from None
    if len(rows) < 2:
        raise ScenarioError(f"{path}: an input file needs a header row (time, component.variable, ...) and a row "
                            f"of values")
    header = [name.strip() for name in rows[0]]
    values = []
    for number, row in enumerate(rows[1:], start=2):
        try:
            if len(row) != len(header):
                raise ValueError
            values.append(tuple(float(value) for value in row))
        except ValueError:
            raise ScenarioError(f"{path}:{number}: '{','.join(row)}' is not {len(header)} numbers; write one "
                                f"number per column of the header") from None
    if len(set(header)) != len(header):
        raise ScenarioError(f"{path}:1: a column is named twice; name each column once")
    return as_table(np.array(values, dtype=[(name, np.float64) for name in header]), str(path), file_lines=True)


def with_input(system: System, series: np.ndarray, origin: str = "input", file: Path | None = None):
    """``system``'s scenario with ``series`` driving the variables it names: a signal for each
    continuous Real input, events for the rest. ``file`` (an input file) is named in messages."""
    scenario = system.scenario
    times = series["time"].astype(np.float64)
    driven, signals, events = set(), [], {}
    for column in series.dtype.names:
        if column == "time":
            continue
        where = Where(file, None, f"column {column}") if file else f"{origin}: column {column}"
        target = split_path(column)
        variable = _settable(system, target, where)
        values, kind = np.asarray(series[column]), kind_of(variable)
        if kind == "Real" and variable.variability == "continuous":
            options = {"signal": "table", "times": times.tolist(), "values": values.astype(np.float64).tolist(),
                       "interpolation": "linear"}
            signals.append(SignalSpec(target, options, where))
        else:
            for time, value in _holds(times, values, scenario.start, scenario.stop):
                events.setdefault(time, {})[target] = _as_kind(kind, value.item())
        if any(target in event.values for event in scenario.events):
            raise ScenarioError(f"{where}: the scenario's events set {column} already; drop the column or "
                                f"the events")
        driven.add(target)
    kept = [spec for spec in scenario.inputs if spec.target not in driven]  # the input replaces a signal
    added = [EventSpec(time, values, Where(file, None, "events") if file else f"{origin}: events")
             for time, values in events.items()]
    return replace(scenario, inputs=kept + signals,
                   events=sorted(scenario.events + added, key=lambda event: event.time))


def _settable(system: System, target: tuple, where):
    """The variable ``target`` names if an input table may drive it: an input nothing is
    connected to, or a tunable parameter."""
    name, variable_name = target
    component = system.components.get(name)
    if component is None or variable_name not in component.variables:
        raise ScenarioError(f"{where}: no variable {name}.{variable_name} in the scenario; name columns "
                            f"component.variable (components: {', '.join(system.components)})")
    variable = component.variables[variable_name]
    if variable.causality == "input":
        if any(connection.target == target for connection in system.connections):
            raise ScenarioError(f"{where}: {name}.{variable_name} is connected; drive an unconnected input")
        return variable
    if variable.causality == "parameter" and variable.variability == "tunable":
        return variable
    raise ScenarioError(f"{where}: {name}.{variable_name} is a {variable.variability} {variable.causality}; "
                        f"an input table drives unconnected inputs and tunable parameters")


def _holds(times: np.ndarray, values: np.ndarray, start: float, stop: float):
    """(time, value) where a held value takes effect: the value at ``start``, then each change
    up to ``stop``."""
    first = max(int(np.searchsorted(times, start, side="right")) - 1, 0)
    yield start, values[first]
    for k in range(first + 1, len(times)):
        if times[k] > stop:
            break
        if values[k] != values[k - 1]:
            yield float(times[k]), values[k]


def _as_kind(kind: str, value):
    """A number of a column as the variable's kind of value: a Boolean from 0 and 1, an
    Integer from a whole float (anything else is left for the event's check to refuse)."""
    if kind == "Boolean" and value in (0, 1):
        return bool(value)
    if kind in ("Integer", "Enumeration") and isinstance(value, float) and value.is_integer():
        return int(value)
    return value
