"""The execution: owns the FMU instances and the clock, and runs a checked system.

A macro step at time t, as in a fixed-step master:

1. events due at t are applied; signals are written into their inputs;
2. the communication point is resolved (:mod:`cosim.graph`'s plan): outputs are read and
   connected inputs written in dependency order, algebraic loops iterated to a fixed point;
3. the row for t is recorded;
4. the components step from t: all from the values at t (Jacobi), or one after another
   in scenario order, each taking the outputs of those stepped before it (Gauss-Seidel).

A component with ``step_multiple`` m takes part only every m-th macro step, with a step
of m macro steps; in between its inputs and outputs hold.
"""

import math
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import fmpy
import numpy as np
import pythonfmu

from .errors import UserError
from .graph import Loop, Read, Write
from .observer import CsvRecorder, Progress, ThinnedHistory, write_summary
from .plotting import plot_signals
from .scenario import Scenario, load_scenario
from .slave import FmuError, FmuSlave
from .system import System, build_system


class RunError(UserError):
    """A run stopped; what it computed up to then is in its result folder."""


@dataclass
class Results:
    """What a run produced. ``data`` holds the recorded rows as a structured array."""

    folder: Path
    csv: Path
    summary: dict
    plots: list = field(default_factory=list)

    @property
    def data(self) -> np.ndarray:
        from fmpy.util import read_csv
        return read_csv(str(self.csv))

    def __getitem__(self, column):
        return self.data[column]


def run(scenario, out_dir=None, *, set_values: dict | None = None, stop_time: float | None = None,
        algorithm: str | None = None, progress: bool | None = None) -> Results:
    """Run a scenario file (or a loaded :class:`Scenario`) and return its results.

    ``set_values`` maps ``"component.variable"`` to a start value; ``stop_time`` and
    ``algorithm`` ("jacobi" or "gauss-seidel") override the file's.
    """
    overrides = {}
    if stop_time is not None:
        overrides["stop"] = stop_time
    if algorithm is not None:
        if algorithm not in ("jacobi", "gauss-seidel"):
            raise UserError(f"--algorithm {algorithm}: use jacobi or gauss-seidel")
        overrides["algorithm"] = algorithm
    if isinstance(scenario, Scenario):
        if overrides:
            raise UserError("pass overrides with a scenario path, not a loaded Scenario")
    else:
        scenario = load_scenario(scenario, overrides)
    values = {tuple(key.split(".", 1)): value for key, value in (set_values or {}).items()}
    system = build_system(scenario, values)
    folder = Path(out_dir) if out_dir else Path("results") / scenario.path.stem
    return Execution(system, folder, progress).run()


class Execution:
    """Runs one :class:`System` into one result folder."""

    def __init__(self, system: System, folder: Path, progress: bool | None = None):
        self.system = system
        self.scenario = system.scenario
        self.folder = folder
        self.progress_enabled = progress
        self.slaves: dict = {}
        self.cache: dict = {}  # (component, variable) -> latest value
        self.step_index = 0

    # --- the run ------------------------------------------------------------------------

    def run(self) -> Results:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise UserError(f"cannot create the result folder {self.folder}: {error.strerror}; "
                            f"pass -o with a folder you can write to") from None
        columns = [f"{c}.{v}" for c, v in self.system.record]
        recorder = CsvRecorder(self.folder / "result.csv", columns)
        history = ThinnedHistory()
        progress = Progress(self.scenario.steps, self.progress_enabled)
        started = time.perf_counter()
        error = None
        try:
            self._instantiate()
            self._prepare()
            self._loop(recorder, history, progress)
        except (FmuError, RunError) as failure:
            error = failure
        finally:
            progress.close()
            recorder.close()
            wall = time.perf_counter() - started
            for slave in self.slaves.values():
                slave.close()
        plots = self._plots(history)
        summary = self._summary(wall, recorder.rows, error, plots)
        write_summary(self.folder / "summary.json", summary)
        if error is not None:
            kept = f"{recorder.rows} rows up to t={self._time(self.step_index):g} s"
            raise RunError(f"{error} (the {kept} are kept in {self.folder})") from None
        return Results(self.folder, recorder.path, summary, plots)

    def _time(self, k):
        return self.scenario.start + k * self.scenario.step

    def _instantiate(self):
        for name, component in self.system.components.items():
            slave = FmuSlave(component.path, instance_name=name)
            self.slaves[name] = slave
            slave.initialize(self.scenario.start, component.start_values)

    def _prepare(self):
        """Make the FMI accessors the step loop uses (no allocation in the loop)."""
        system = self.system
        self.plan = []
        for op in system.plan:
            if isinstance(op, Read):
                self.plan.append(("read", op.component, self.slaves[op.component].reader(op.variables),
                                  [(op.component, v) for v in op.variables]))
            elif isinstance(op, Write):
                self.plan.append(("write", op.component) + self._writer(op.component, op.connections))
            else:
                self.plan.append(("loop", op, self._loop_accessors(op)))
        self.multiples = {name: c.step_multiple for name, c in system.components.items()}
        self.signals = self._grouped_signals()
        self.events = list(system.events)
        self.step_io = {}  # for Gauss-Seidel: per component, its inputs' writer and outputs' reader
        for name in system.components:
            numbers = [i for i, c in enumerate(system.connections) if c.target[0] == name]
            sources = sorted({c.source[1] for c in system.connections if c.source[0] == name})
            reader = self.slaves[name].reader(sources) if sources else None
            self.step_io[name] = (self._writer(name, numbers) if numbers else None,
                                  (reader, [(name, v) for v in sources]))
        outputs = {(c, v) for c, v in system.record if system.components[c].variables[v].causality == "output"}
        self.record_keys = list(system.record)
        others = {}
        for c, v in system.record:
            if (c, v) not in outputs:
                others.setdefault(c, []).append(v)
        self.record_readers = [(self.slaves[c].reader(vs), [(c, v) for v in vs]) for c, vs in others.items()]

    def _writer(self, component, numbers):
        connections = [self.system.connections[n] for n in numbers]
        writer = self.slaves[component].writer([c.target[1] for c in connections])
        links = [(c.source, c.gain, c.offset, c.target_type == "Real") for c in connections]
        return writer, links

    def _loop_accessors(self, loop: Loop):
        writers = {}
        for number in loop.connections:
            writers.setdefault(self.system.connections[number].target[0], []).append(number)
        readers = {}
        for component, variable in loop.outputs:
            readers.setdefault(component, []).append(variable)
        return ([self._writer(c, numbers) for c, numbers in writers.items()],
                [(self.slaves[c].reader(vs), [(c, v) for v in vs]) for c, vs in readers.items()])

    def _grouped_signals(self):
        grouped = {}
        for (component, variable), signal in self.system.signals:
            grouped.setdefault(component, []).append((variable, signal))
        return [(c, self.slaves[c].writer([v for v, _ in items]), [s for _, s in items])
                for c, items in grouped.items()]

    def _loop(self, recorder, history, progress):
        scenario, total = self.scenario, self.scenario.steps
        decimation, jacobi = scenario.decimation, scenario.algorithm == "jacobi"
        order = list(self.system.components)
        for k in range(total + 1):
            self.step_index = k
            t = self._time(k)
            active = {name for name in order if k % self.multiples[name] == 0}
            self._apply_events(t)
            for component, writer, signals in self.signals:
                if component in active:
                    writer([signal(t) for signal in signals])
            self._resolve(active, t)
            if k % decimation == 0 or k == total:
                row = self._record_row()
                recorder.record(t, row)
                history.record(t, row)
            if k == total:
                break
            stepping = [name for name in order if name in active]
            if jacobi:
                for name in stepping:
                    self._step(name, k, total)
            else:
                for name in stepping:
                    writer = self.step_io[name][0]
                    if writer:
                        self._write(*writer)
                    self._step(name, k, total)
                    reader, keys = self.step_io[name][1]
                    if reader:
                        self._store(reader(), keys, self._time(k + 1))
            progress.update(k + 1, self._time(k + 1))

    def _step(self, name, k, total):
        multiple = self.multiples[name]
        self.slaves[name].step(min(multiple, total - k) * self.scenario.step)

    def _apply_events(self, t):
        while self.events and self.events[0][0] <= t + 1e-9 * self.scenario.step:
            _, values = self.events.pop(0)
            for (component, variable), value in values.items():
                self.slaves[component].set({variable: value})

    def _resolve(self, active, t):
        for kind, component, *rest in self.plan:
            if kind == "read":
                if component in active:
                    reader, keys = rest
                    self._store(reader(), keys, t)
            elif kind == "write":
                if component in active:
                    self._write(*rest)
            else:
                if any(name in active for name in component.components):
                    self._solve_loop(component, rest[0], t)

    def _write(self, writer, links):
        cache = self.cache
        writer([cache[source] * gain + offset if real else cache[source]
                for source, gain, offset, real in links])

    def _store(self, values, keys, t):
        for key, value in zip(keys, values):
            if value != value or value in (math.inf, -math.inf):
                raise RunError(f"{key[0]}: output {key[1]} is {value} at t={t:g} s")
            self.cache[key] = value

    def _solve_loop(self, loop: Loop, accessors, t):
        """Fixed-point iteration at a communication point, each pass from the same FMU states."""
        writers, readers = accessors
        slaves = [self.slaves[name] for name in loop.components]
        snapshots = [slave.get_state() for slave in slaves]
        tolerance = self.scenario.loop_tolerance
        try:
            for _ in range(self.scenario.max_iterations):
                previous = {key: self.cache.get(key, 0.0) for _, keys in readers for key in keys}
                for key in previous:
                    self.cache.setdefault(key, 0.0)
                for writer in writers:
                    self._write(*writer)
                for reader, keys in readers:
                    self._store(reader(), keys, t)
                change = max(abs(self.cache[k] - previous[k]) / (1.0 + abs(self.cache[k])) for k in previous)
                if change <= tolerance:
                    return
                for slave, snapshot in zip(slaves, snapshots):
                    slave.set_state(snapshot)
            raise RunError(f"algebraic loop {' -> '.join(loop.cycle)} did not converge to "
                           f"{tolerance:g} in {self.scenario.max_iterations} iterations at t={t:g} s")
        finally:
            for slave, snapshot in zip(slaves, snapshots):
                slave.free_state(snapshot)

    def _record_row(self):
        for reader, keys in self.record_readers:
            for key, value in zip(keys, reader()):
                self.cache[key] = value
        return [self.cache[key] for key in self.record_keys]

    # --- after the run ------------------------------------------------------------------

    def _plots(self, history):
        if not history.rows:
            return []
        columns = {key: [row[i] for row in history.rows] for i, key in enumerate(self.record_keys)}
        units = {f"{c}.{v}": self.system.unit(c, v) for c, v in self.record_keys}
        plots = []
        specs = self.scenario.plots or [None]
        for index, spec in enumerate(specs):
            if spec is None:
                signals = [k for k in self.record_keys]
                title, file, x = self.scenario.description or self.scenario.path.stem, "plot.png", None
            else:
                signals, title, file, x = spec.signals, spec.title, spec.file, spec.x
            path = self.folder / file
            plot_signals(columns[x] if x else history.times,
                         {f"{c}.{v}": columns[(c, v)] for c, v in signals}, units, path, title=title,
                         x_label=f"{x[0]}.{x[1]} [{self.system.unit(*x)}]" if x else "time [s]")
            plots.append(path)
        return plots

    def _summary(self, wall, rows, error, plots):
        simulated = self._time(self.step_index) - self.scenario.start
        in_fmus = {name: slave.call_seconds for name, slave in self.slaves.items()}
        fmu_total = sum(in_fmus.values())
        return {
            "scenario": str(self.scenario.path),
            "description": self.scenario.description,
            "status": "failed" if error else "completed",
            "error": str(error) if error else None,
            "algorithm": self.scenario.algorithm,
            "start": self.scenario.start, "stop": self.scenario.stop, "step": self.scenario.step,
            "simulated_time_s": simulated,
            "macro_steps": self.step_index,
            "rows": rows,
            "wall_time_s": wall,
            "real_time_factor": simulated / wall if wall > 0 else None,
            "fmu_call_time_s": in_fmus,
            "master_time_s": wall - fmu_total,
            "warnings": self.system.warnings,
            "files": {"csv": "result.csv", "plots": [p.name for p in plots]},
            "versions": {"singletrack": _version(), "fmpy": fmpy.__version__,
                         "pythonfmu": pythonfmu.__version__, "numpy": np.__version__,
                         "python": platform.python_version()},
            "document": self.scenario.document,
        }


def _version():
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("singletrack")
    except PackageNotFoundError:
        return "unknown"
