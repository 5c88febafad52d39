"""What a run reports when it ends: the summary (JSON) and the plots."""

import platform
from pathlib import Path

from .system import System


def summary(system: System, execution, *, wall: float, loop_seconds: float, rows: int, rows_written: bool,
            error, completed: bool, plots: list, hardware, set_values: dict, terminated=None, mat: bool = False,
            input_columns: list = ()) -> dict:
    """The run's summary: status (completed, stopped by its step_finished, terminated by an FMU
    that asked to end (``terminated``, a :class:`cosim.slave.FmuTerminated`), failed,
    interrupted, failed_condition: see :class:`cosim.api.RunError`), timing, versions, and the
    scenario as it was run (``input_columns``: the variables an input table drove)."""
    import fmpy
    import numpy as np
    import pythonfmu
    scenario = system.scenario
    steps = min(execution.step_index, scenario.steps)  # macro steps made
    simulated = steps * scenario.step
    in_fmus = {name: slave.call_seconds for name, slave in execution.slaves.items()} if execution.timing else None
    real_time = None
    if execution.timer:
        real_time = {**execution.timer.figures(), "components": hardware.summary()}
    return {
        "scenario": str(scenario.path) if scenario.path else scenario.name,
        "description": scenario.description,
        "status": getattr(error, "status", "failed") if error else "terminated" if terminated
        else "completed" if completed else "stopped",
        "error": str(error) if error else None,
        "terminated_by": {"component": terminated.component, "time": terminated.time, "reached": terminated.reached,
                          "message": str(terminated)} if terminated else None,
        "algorithm": scenario.algorithm,
        "start": scenario.start, "stop": scenario.stop, "step": scenario.step,
        "simulated_time_s": simulated,
        "macro_steps": steps,
        "rows": rows,
        "wall_time_s": wall,
        "real_time_factor": simulated / wall if wall > 0 else None,
        "step_loop_time_s": loop_seconds,
        "fmu_call_time_s": in_fmus,  # with timing only
        "master_time_s": loop_seconds - sum(in_fmus.values()) if in_fmus is not None else None,
        "set_values": {f"{c}.{v}": value for (c, v), value in set_values.items()},
        "input_columns": list(input_columns),
        "warnings": system.warnings,
        "real_time": real_time,
        "files": {"csv": "result.csv" if rows_written else None, "mat": "result.mat" if rows_written and mat else None,
                  "plots": [p.name for p in plots]},
        "versions": {"singletrack": package_version(), "fmpy": fmpy.__version__,
                     "pythonfmu": pythonfmu.__version__, "numpy": np.__version__,
                     "python": platform.python_version()},
        "document": scenario.document,
    }


def plots(system: System, history, record_keys: list, folder: Path) -> list:
    """The scenario's plots (or one of everything recorded) from the thinned history: a
    plot of one signal against an ``x`` of the same unit is a trajectory."""
    if not history.rows:
        return []
    from .plotting import Circle, axis_label, plot_signals, plot_trajectory  # matplotlib loads only when drawn
    from .fmi_types import kind_of
    scenario = system.scenario
    times, *columns = zip(*history.rows)
    columns = dict(zip(record_keys, columns))
    units = {f"{c}.{v}": system.unit(c, v) for c, v in record_keys}
    kinds = {f"{c}.{v}": kind_of(system.components[c].variables[v]) for c, v in record_keys}
    paths = []
    for spec in scenario.plots or [None]:
        if spec is None:
            signals, title, file, x = record_keys, scenario.description or scenario.name, "plot.png", None
        else:
            signals, title, file, x = spec.signals, spec.title, spec.file, spec.x
        path = folder / file
        labels = {key: axis_label(f"{key[0]}.{key[1]}", system.unit(*key), kinds[".".join(key)])
                  for key in signals + ([x] if x else [])}
        if x and len(signals) == 1 and system.unit(*x) == system.unit(*signals[0]):
            circle = (spec.reference or {}).get("circle")
            plot_trajectory(columns[x], columns[signals[0]], labels[x], labels[signals[0]], path, title=title,
                            reference=Circle(circle["center"], circle["radius"]) if circle else None)
        else:
            plot_signals(columns[x] if x else times, {f"{c}.{v}": columns[(c, v)] for c, v in signals}, units,
                         path, title=title, x_label=labels[x] if x else "time [s]", kinds=kinds,
                         x_kind=kinds[".".join(x)] if x else "Real")
        paths.append(path)
    return paths


def package_version() -> str:
    """The installed singletrack distribution's version (cosim ships in it)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("singletrack")
    except PackageNotFoundError:
        return "unknown"
