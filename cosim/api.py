"""The master's front door: :func:`run` a scenario, or :func:`prepare` it once and run it
many times (a bisection, a fit, a sweep worker).

A scenario is a YAML file, an SSP package (``.ssp``, ``.ssd``) or a mapping with the
file's schema. Without ``out_dir`` nothing is written and the results stay in memory;
with it, ``result.csv``, ``summary.json`` and the plots go there as the run goes.
"""

import difflib
import gc
import math
import shutil
import signal
import tempfile
import threading
import time
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np
from fmpy import extract

from . import report
from .algorithm import AlgorithmError
from .errors import ConditionFailed, UserError
from .execution import Execution, Interrupted
from .inputs import as_table, read_csv, with_input
from .observers import HardwareFigures, Progress, ThinnedHistory, write_summary
from .recording import REAL_TIME_BLOCK, ROWS_PER_BLOCK, Recorder, RecordingError
from .result_folder import claimed
from .scenario import ALGORITHMS, Scenario, ScenarioError, load_scenario  # noqa: F401 (ScenarioError: cosim.ScenarioError)
from .slave import FmuError, FmuTerminated
from .system import System, build_system, start_values_with
from .timer import DeadlineError


class RunError(UserError):
    """A run stopped; what it computed up to then is kept (``results``, and the result
    folder if it had one). ``status`` as the summary's: ``failed`` (an error),
    ``interrupted`` (Ctrl-C, SIGTERM) or ``failed_condition`` (a fail_if condition held, or
    too many deadlines were missed); ``exit_status`` the command's for it."""

    EXIT_STATUS = {"failed": 1, "failed_condition": 3, "interrupted": 130}

    def __init__(self, message: str, results=None, status: str = "failed"):
        super().__init__(message)
        self.results, self.status = results, status
        self.exit_status = self.EXIT_STATUS[status]

    @property
    def interrupted(self) -> bool:
        return self.status == "interrupted"


@dataclass
class Results:
    """What a run produced. ``data`` holds the recorded rows as a structured array (the
    columns ``time`` and ``component.variable``), computed once."""

    summary: dict
    folder: Path | None = None
    plots: list = field(default_factory=list)
    _recorder: Recorder | None = None

    @property
    def csv(self) -> Path | None:
        return self.folder / "result.csv" if self.folder else None

    @cached_property
    def data(self) -> np.ndarray:
        return self._recorder.data()

    def __getitem__(self, column):
        return self.data[column]


def run(scenario, out_dir=None, *, set_values: dict | None = None, stop_time: float | None = None,
        algorithm: str | None = None, output=None, input=None, mat: bool | None = None,
        progress: bool | None = None, plots: bool = True, step_finished=None, folder: Path | None = None,
        timing: bool = False, until_interrupted: bool = False) -> Results:
    """Run ``scenario`` once and return its results.

    ``set_values`` maps ``"component.variable"`` to a start value (text is parsed as the
    variable's type); ``stop_time`` and ``algorithm`` ("jacobi" or "gauss-seidel") override
    the scenario's; ``output`` and ``input`` as :func:`prepare`'s; ``mat`` (None: the
    scenario's ``record.mat``) writes ``result.mat`` too; ``step_finished(t, execution)``,
    called after each communication point, ends the run there by returning False (as in
    fmpy; ``execution.latest(component, variable)`` reads what the point resolved);
    ``folder`` is what a mapping's relative paths are relative to; ``plots=False`` draws
    nothing; ``timing=True`` times every FMI call, for the summary's split of the step
    loop's time into the FMUs' and the master's; ``until_interrupted`` as :func:`prepare`'s.
    """
    with prepare(scenario, stop_time=stop_time, algorithm=algorithm, folder=folder, output=output,
                 input=input, until_interrupted=until_interrupted) as prepared:
        return prepared.run(out_dir, set_values=set_values, mat=mat, progress=progress, plots=plots,
                            step_finished=step_finished, timing=timing)


def prepare(scenario, *, stop_time: float | None = None, algorithm: str | None = None,
            folder: Path | None = None, output=None, input=None, until_interrupted: bool = False) -> "Prepared":
    """The scenario checked against its FMUs, each FMU read and extracted once (an ``.ssp``
    unpacked too), into a scratch folder that :meth:`Prepared.close` removes.

    ``output`` (as fmpy's): the variables to record, ``"component.variable"``, instead of
    the scenario's (its plots of other variables are left out). ``input`` (as fmpy's): a
    structured array or DataFrame with a ``time`` column and ``component.variable`` columns,
    or the path of such a CSV file, driving those variables (see :mod:`cosim.inputs`).
    ``until_interrupted`` (as ``experiment.stop: .inf``, Simulink's inf): no stop time, for a
    system with hardware: the FMUs are told none, and the run goes on, its rows streaming to
    disk, until Ctrl-C or SIGTERM."""
    if until_interrupted and stop_time is not None:
        raise UserError(f"a stop time ({stop_time:g} s) and until_interrupted: give one of them")
    overrides = {}
    if stop_time is not None:
        overrides["stop"] = stop_time
    if until_interrupted:
        overrides["until_interrupted"] = True
    if algorithm is not None:
        if algorithm not in ALGORITHMS:
            raise UserError(f"algorithm {algorithm}: use jacobi or gauss-seidel")
        overrides["algorithm"] = algorithm
    if isinstance(scenario, Scenario) and overrides:
        raise UserError("pass stop_time, algorithm and until_interrupted with a scenario file or mapping, not a "
                        "loaded Scenario")
    scratch = Path(tempfile.mkdtemp(prefix="cosim_"))
    try:
        if not isinstance(scenario, (Scenario, dict)):
            from .ssp import scenario_source  # an .ssp or .ssd package runs as a scenario
            scenario, folder = scenario_source(scenario, scratch / "package")
        if not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario, overrides, folder)
        system, driven = build_system(scenario), []
        if scenario.until_interrupted and not system.real_time:
            raise UserError(f"{scenario.origin}: no stop time (experiment.stop .inf, --until-interrupted) is for a run "
                            f"with hardware, which keeps to the wall clock; a simulation would run flat out until "
                            f"stopped: give it a stop time")
        if output is not None or input is not None:
            shaped, driven = _with_output_and_input(system, output, input)
            system = build_system(shaped)
        return Prepared(system, scratch, driven)
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise


class Prepared:
    """A checked system, ready to run many times; :meth:`close` (or ``with``) removes the
    extracted FMUs."""

    def __init__(self, system: System, scratch: Path, input_columns: list = ()):
        self.system, self._scratch, self.input_columns = system, scratch, list(input_columns)
        self.unzip_dirs = {name: extract(component.path, unzipdir=str(scratch / "fmus" / name))
                           for name, component in system.components.items()}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        shutil.rmtree(self._scratch, ignore_errors=True)

    def run(self, out_dir=None, *, set_values: dict | None = None, mat: bool | None = None,
            progress: bool | None = None, plots: bool = True, step_finished=None, timing: bool = False) -> Results:
        """One run, with ``set_values`` (``"component.variable"`` or (component, variable) to
        value) over the scenario's start values; the rest as :func:`run`."""
        values = {_variable_key(key): value for key, value in (set_values or {}).items()}
        start_values = start_values_with(self.system, values)
        mat = self.system.scenario.mat if mat is None else mat
        with claimed(out_dir) as result_folder:
            return self._run(result_folder, values, start_values, mat, progress, plots, step_finished, timing)

    def _run(self, result_folder, values, start_values, mat, progress, plots, step_finished, timing) -> Results:
        system = self.system
        folder = result_folder.work if result_folder else None
        recorder = _recorder(system, folder, mat)
        history = ThinnedHistory() if folder and plots else None
        open_ended = system.scenario.until_interrupted
        bar = Progress(None if open_ended else system.scenario.steps, progress, unit="macro steps" if open_ended else None)
        execution = Execution(system, start_values, unzip_dirs=self.unzip_dirs, timing=timing, say=bar.say)
        hardware = HardwareFigures(execution.slaves, {n: c for n, c in system.components.items() if c.real_time})
        execution.observers = [o for o in (recorder, history, bar if bar.enabled else None,
                                           hardware if system.real_time else None) if o is not None]
        error, loop_seconds, completed, terminated = None, 0.0, True, None
        started = time.perf_counter()
        previous = _stop_on_signals(execution.interrupted)
        try:
            execution.initialize()
            loop_started = time.perf_counter()
            if system.real_time:  # what exists now is never collected again: short collector pauses
                gc.collect()
                gc.freeze()
            try:
                completed = execution.run(step_finished)
            except FmuTerminated as request:  # the run's end, as the FMU asks
                terminated = request
            finally:
                loop_seconds = time.perf_counter() - loop_started
                gc.unfreeze()
            if execution.timer:
                execution.timer.check(min(execution.step_index, system.scenario.steps),
                                      system.scenario.max_missed_deadlines)
        except (FmuError, AlgorithmError, DeadlineError, RecordingError) as failure:
            error = failure
        except ConditionFailed as failure:
            error = RunError(str(failure), status="failed_condition")
        except (Interrupted, KeyboardInterrupt):
            error = RunError(f"interrupted at t={execution.time:g} s", status="interrupted")
        finally:
            execution.close()  # first: hardware stops its motors here
            _restore_signals(previous)
            bar.close()
            recorder.close()
            wall = time.perf_counter() - started
        try:
            drawn = report.plots(system, history, execution.record_keys, folder) if history else []
        except OSError as failure:  # a full disk
            drawn, error = [], error or RecordingError(f"cannot write the plots in {folder}: {failure.strerror}; "
                                                       f"free some space or give another folder")
        summary = report.summary(system, execution, wall=wall, loop_seconds=loop_seconds, rows=recorder.rows,
                                 rows_written=folder is not None, error=error, completed=completed, plots=drawn, hardware=hardware,
                                 set_values=values, terminated=terminated, mat=mat,
                                 input_columns=self.input_columns)
        if folder:
            try:
                write_summary(folder / "summary.json", summary)
            except OSError as failure:
                error = error or RecordingError(f"cannot write summary.json: {failure.strerror}; free some space "
                                                f"or give another folder")
                summary["status"] = "failed"
            folder = recorder.folder = result_folder.publish(summary["status"])
            drawn = [folder / path.name for path in drawn]
        results = Results(summary, folder, drawn, recorder)
        if error is not None:
            where = f" in {folder}" if folder else " in the error's results"
            kept = f" (the {recorder.rows} rows up to t={execution.time:g} s are kept{where})" if recorder.rows else ""
            raise RunError(f"{error}{kept}", results, summary["status"]) from None
        return results

    def check(self):
        """What a run does before its first step, without the step: each FMU instantiated and
        initialised with the scenario's start values, then freed (the FMUs' own checks of
        their parameters). Not for a system with hardware, which would move."""
        if self.system.real_time:
            raise UserError("a system with hardware is not initialised to check it")
        execution = Execution(self.system, unzip_dirs=self.unzip_dirs)
        try:
            execution.initialize()
        except FmuError as error:
            raise UserError(str(error)) from None
        finally:
            execution.close()


def _variable_key(key) -> tuple:
    """``"component.variable"`` or (component, variable) as the tuple."""
    parts = key.split(".", 1) if isinstance(key, str) else list(key)
    if len(parts) != 2 or not all(parts):
        raise UserError(f"set_values: {key!r} must name a variable as 'component.variable'")
    return tuple(parts)


def _recorder(system: System, folder: Path | None, mat: bool) -> Recorder:
    """The recorded rows' observer: ``result.rows`` and ``result.csv`` (with ``mat``
    ``result.mat`` too) in ``folder``, or memory; a real-time run's on disk every second."""
    scenario = system.scenario
    per_block = math.ceil(REAL_TIME_BLOCK / (scenario.step * scenario.decimation)) if system.real_time \
        else ROWS_PER_BLOCK
    return Recorder([f"{c}.{v}" for c, v in system.record],
                    [system.components[c].variables[v].type for c, v in system.record],
                    folder, scenario.steps // scenario.decimation + 2, mat=mat, rows_per_block=per_block)


def _with_output_and_input(system: System, output, series) -> tuple:
    """``system``'s scenario recording ``output`` (its plots of what is not recorded left
    out) and driven by ``series`` (an input table or CSV file, :mod:`cosim.inputs`); and the
    variables the table drives."""
    scenario, driven = system.scenario, []
    if series is not None:
        file = Path(series) if isinstance(series, (str, Path)) else None
        table = read_csv(file) if file else as_table(series)
        scenario, driven = with_input(system, table, file=file), list(table.dtype.names[1:])
    if output is not None:
        record = [_output_key(system, name) for name in ([output] if isinstance(output, str) else output)]
        shown = [plot for plot in scenario.plots if all(s in record for s in plot.signals + [plot.x] if s)]
        scenario = replace(scenario, record=record, plots=shown)
    return scenario, driven


def _output_key(system: System, name: str) -> tuple:
    """An ``output`` entry as (component, variable), one line if the system has no such variable."""
    component, _, variable = str(name).partition(".")
    if component not in system.components:
        raise UserError(f"output {name}: no component '{component}'; name a variable as component.variable "
                        f"(components: {', '.join(system.components)})")
    variables = system.components[component].variables
    if variable not in variables:
        close = difflib.get_close_matches(variable, variables, n=3)
        hint = f"did you mean {', '.join(f'{component}.{c}' for c in close)}?" if close else \
            "`singletrack fmus` lists the variables"
        raise UserError(f"output {name}: component {component} has no variable '{variable}'; {hint}")
    return component, variable


def _stop_on_signals(event: threading.Event):
    """Ctrl-C and SIGTERM stop the run at the next macro step, never inside an FMU call
    (an exception there would leave a pythonfmu FMU broken, and motors running)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return {sig: signal.signal(sig, lambda signum, frame: event.set()) for sig in (signal.SIGINT, signal.SIGTERM)}


def _restore_signals(previous):
    for sig, handler in (previous or {}).items():
        signal.signal(sig, handler)

