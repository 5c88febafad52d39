"""Run one FMU on its own through fmpy: start values in, a CSV and a plot out."""

import difflib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.util import write_csv

from cosim.errors import FmuLog, UserError
from cosim.fmi_types import typed
from cosim.resolver import resolve
from cosim.result_folder import make_folder


@dataclass
class StandaloneRun:
    """Where a standalone run wrote its results."""

    csv: Path
    plot: Path
    result: np.ndarray


def resolve_fmu(name_or_path: str) -> Path:
    """An FMU by our name (built on demand) or by path."""
    return resolve(name_or_path, Path.cwd())


def parse_assignments(fmu: Path, assignments: list[str]) -> dict:
    """``name=value`` strings to start values typed as the FMU declares them."""
    variables = {v.name: v for v in read_model_description(fmu).modelVariables}
    values = {}
    for assignment in assignments:
        name, sep, text = assignment.partition("=")
        name = name.strip()
        if not sep:
            raise UserError(f"--set {assignment}: write NAME=VALUE, e.g. --set phi_B=0.05")
        if name not in variables:
            close = difflib.get_close_matches(name, variables, n=3)
            hint = f"did you mean {', '.join(close)}?" if close else f"see `singletrack fmus {fmu.stem}`"
            raise UserError(f"--set {assignment}: {fmu.name} has no variable '{name}'; {hint}")
        try:
            values[name] = typed(variables[name], text, text=True)
        except ValueError as error:
            raise UserError(f"--set {assignment}: {error}") from None
    return values


def simulate(fmu: Path, out_dir: Path, start_values: dict, stop_time: float | None,
             output_interval: float) -> StandaloneRun:
    """Simulate ``fmu`` alone; write ``result.csv`` and ``result.png`` into ``out_dir``."""
    if not output_interval > 0:
        raise UserError(f"--output-interval {output_interval}: the interval must be positive")
    if stop_time is not None and not stop_time > 0:
        raise UserError(f"--stop-time {stop_time}: the stop time must be after the start (0 s)")
    make_folder(out_dir)  # before the simulation: a folder that cannot be is one line, not lost work
    log = FmuLog()
    try:
        result = simulate_fmu(fmu, stop_time=stop_time, output_interval=output_interval,
                              start_values=start_values, logger=log, debug_logging=True)
    except FMICallException as error:
        raise UserError(f"{fmu.name}: {log.reason(at_least=3) or error}") from None
    csv, png = out_dir / "result.csv", out_dir / "result.png"
    write_csv(csv, booleans_as_integers(result))
    failure = log.reason(at_least=3)
    if failure:  # fmpy ends a run quietly when the FMU refuses a step
        raise UserError(f"{fmu.name}: {failure} (the {len(result)} rows computed are in {csv})")
    units = {v.name: v.unit or (v.declaredType.unit if v.declaredType else None)
             for v in read_model_description(fmu).modelVariables}
    signals = [name for name in result.dtype.names if name != "time"]
    from cosim.plotting import plot_signals  # matplotlib loads only when something is drawn
    plot_signals(result["time"], {name: result[name] for name in signals}, units, png,
                 title=f"{fmu.stem} alone")
    return StandaloneRun(csv, png, result)


def booleans_as_integers(result: np.ndarray) -> np.ndarray:
    """The result with Boolean columns as 0/1, which ``fmpy.util.read_csv`` reads back."""
    dtype = [(name, np.int32 if result.dtype[name] == np.bool_ else result.dtype[name])
             for name in result.dtype.names]
    return result.astype(dtype)
