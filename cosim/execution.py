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

import gc
import math
import platform
import signal
import threading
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

#: Outputs of a hardware component that describe its link, summarised per run (name in the summary):
#: the step's telegram time, and the time from a sensor reading to the command computed from it.
LINK_OUTPUTS = {"round_trip": "latency", "command_delay": "command_delay"}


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
        algorithm: str | None = None, progress: bool | None = None, plots: bool = True) -> Results:
    """Run a scenario file (or a loaded :class:`Scenario`) and return its results.

    ``plots=False`` skips drawing (for many runs, e.g. a fit).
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
        from .ssp import scenario_file  # an .ssp or .ssd package runs as a scenario
        scenario = load_scenario(scenario_file(scenario), overrides)
    values = {tuple(key.split(".", 1)): value for key, value in (set_values or {}).items()}
    system = build_system(scenario, values)
    folder = Path(out_dir) if out_dir else Path("results") / scenario.path.stem
    return Execution(system, folder, progress, plots).run()


class Execution:
    """Runs one :class:`System` into one result folder."""

    def __init__(self, system: System, folder: Path, progress: bool | None = None, plots: bool = True):
        self.system = system
        self.scenario = system.scenario
        self.folder = folder
        self.progress_enabled = progress
        self.draw_plots = plots
        self.slaves: dict = {}
        self.cache: dict = {}  # (component, variable) -> latest value
        self.step_index = 0
        self.loop_seconds = 0.0  # wall time of the step loop, set-up excluded
        self.missed_deadlines = 0  # real-time runs: macro steps that started late
        self.skipped_slots = 0  # real-time runs with overrun skip: step slots given up to catch up
        self.hardware_steps: dict = {}  # real-time runs: each hardware component's step times, s
        self.link_figures: dict = {}  # real-time runs: component -> {LINK_OUTPUTS output: values, s}

    # --- the run ------------------------------------------------------------------------

    def run(self) -> Results:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise UserError(f"cannot create the result folder {self.folder}: {error.strerror}; "
                            f"pass -o with a folder you can write to") from None
        started = time.perf_counter()
        columns = [f"{c}.{v}" for c, v in self.system.record]
        integers = {f"{c}.{v}" for c, v in self.system.record
                    if self.system.components[c].variables[v].type != "Real"}
        rows = self.scenario.steps // self.scenario.decimation + 2
        recorder = CsvRecorder(self.folder / "result.csv", columns, integers, rows)
        history = ThinnedHistory()
        progress = Progress(self.scenario.steps, self.progress_enabled)
        error = None
        previous = self._catch_signals()
        try:
            self._instantiate()
            self._prepare()
            loop_started = time.perf_counter()
            if self.system.real_time:  # what exists now is never collected again: short collector pauses
                gc.collect()
                gc.freeze()
            try:
                self._loop(recorder, history, progress)
            finally:
                self.loop_seconds = time.perf_counter() - loop_started
                gc.unfreeze()
        except (FmuError, RunError) as failure:
            error = failure
        except KeyboardInterrupt:
            error = RunError(f"interrupted at t={self._time(self.step_index):g} s")
        finally:
            self._restore_signals(previous)
            progress.close()
            recorder.close()
            wall = time.perf_counter() - started
            for slave in self.slaves.values():
                slave.close()
        plots = self._plots(history) if self.draw_plots else []
        summary = self._summary(wall, recorder.rows, error, plots)
        write_summary(self.folder / "summary.json", summary)
        if error is not None:
            kept = f"{recorder.rows} rows up to t={self._time(self.step_index):g} s"
            raise RunError(f"{error} (the {kept} are kept in {self.folder})") from None
        return Results(self.folder, recorder.path, summary, plots)

    def _catch_signals(self):
        """Ctrl-C and SIGTERM stop the run at the next macro step, never inside an FMU call
        (an exception there would leave a pythonfmu FMU broken, and motors running)."""
        self.interrupted = threading.Event()
        if threading.current_thread() is not threading.main_thread():
            return None

        def request_stop(signum, frame):
            self.interrupted.set()
        return {sig: signal.signal(sig, request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}

    def _restore_signals(self, previous):
        for sig, handler in (previous or {}).items():
            signal.signal(sig, handler)

    def _time(self, k):
        return self.scenario.start + k * self.scenario.step

    def _instantiate(self):
        for name, component in self.system.components.items():
            slave = FmuSlave(component.path, instance_name=name)
            self.slaves[name] = slave
            slave.initialize(self.scenario.start, component.start_values)

    def _prepare(self):
        """Compile the plan into closures over ready-made FMI accessors: the step loop then
        allocates no arrays and looks nothing up by name."""
        system = self.system
        self.gauss_seidel = self._gauss_seidel_io() if self.scenario.algorithm == "gauss-seidel" else {}
        self.plan = []  # (components the op belongs to, components whose last step makes it redundant, op)
        for op in system.plan:
            if isinstance(op, Read):
                self.plan.append(({op.component}, self._read_redundant_after(op),
                                  self._read_op(op.component, op.variables)))
            elif isinstance(op, Write):
                self.plan.append(({op.component}, self._write_redundant_after(op),
                                  self._write_op(op.component, op.connections)))
            else:
                self.plan.append((set(op.components), None, self._loop_op(op)))
        self.multiples = {name: c.step_multiple for name, c in system.components.items()}
        self.signals = self._grouped_signals()
        self.events = list(system.events)
        outputs = {key for key in system.record if system.components[key[0]].variables[key[1]].causality == "output"}
        self.record_keys = list(system.record)
        others = {}
        for component, variable in system.record:
            if (component, variable) not in outputs:
                others.setdefault(component, []).append(variable)
        self.record_ops = [self._read_op(c, vs, check=False) for c, vs in others.items()]

    def _read_op(self, component, variables, check=True):
        """A function reading outputs of ``component`` into the cache (and checking them)."""
        read, keys, cache = self.slaves[component].reader(variables), [(component, v) for v in variables], self.cache

        def op(t):
            values = read()
            if check and not math.isfinite(sum(values)):
                self._non_finite(keys, values, t)
            cache.update(zip(keys, values))
        return op

    def _write_op(self, component, numbers):
        """A function writing connected inputs of ``component`` from the cache (Integer and
        Boolean inputs take their source's value unchanged)."""
        connections = [self.system.connections[n] for n in numbers]
        write = self.slaves[component].writer([c.target[1] for c in connections])
        cache = self.cache
        if all(c.target_type == "Real" for c in connections):
            links = [(c.source, c.gain, c.offset) for c in connections]

            def op(t):
                write([cache[source] * gain + offset for source, gain, offset in links])
        else:
            typed = [(c.source, c.gain, c.offset, c.target_type == "Real") for c in connections]

            def op(t):
                write([cache[source] * gain + offset if real else cache[source]
                       for source, gain, offset, real in typed])
        return op

    def _loop_op(self, loop: Loop):
        writers = {}
        for number in loop.connections:
            writers.setdefault(self.system.connections[number].target[0], []).append(number)
        readers = {}
        for component, variable in loop.outputs:
            readers.setdefault(component, []).append(variable)
        writes = [self._write_op(c, numbers) for c, numbers in writers.items()]
        reads = [self._read_op(c, variables) for c, variables in readers.items()]
        return lambda t: self._solve_loop(loop, writes, reads, t)

    def _gauss_seidel_io(self):
        """Per component, in stepping order: the writes of inputs fed by components stepped
        before it in the same macro step, and the reads after its step: the outputs that feed
        later components and all its needed outputs without direct feedthrough. A multi-rate
        component's outputs are read at its own communication points only."""
        order = list(self.system.components)
        position = {name: index for index, name in enumerate(order)}
        needed = self.system.needed_outputs()
        io = {}
        for name in order:
            if self.system.components[name].step_multiple > 1:
                io[name] = (None, None)
                continue
            before = [n for n, c in enumerate(self.system.connections)
                      if c.target[0] == name and position[c.source[0]] < position[name]
                      and self.system.components[c.source[0]].step_multiple == 1]
            later = {c.source[1] for c in self.system.connections
                     if c.source[0] == name and position[c.target[0]] > position[name]}
            later |= {v for c, v in needed if c == name and (c, v) in self.system.state_outputs}
            io[name] = (self._write_op(name, before) if before else None,
                        self._read_op(name, sorted(later)) if later else None)
        return io

    def _read_redundant_after(self, op: Read):
        """Gauss-Seidel reads outputs without feedthrough right after a component's step; at
        the next communication point they are unchanged: the components to have stepped."""
        if self.gauss_seidel and self.gauss_seidel[op.component][1] is not None and \
                all((op.component, v) in self.system.state_outputs for v in op.variables):
            return {op.component}
        return None

    def _write_redundant_after(self, op: Write):
        """Gauss-Seidel wrote these inputs just before the target's step, from outputs without
        feedthrough of components stepped before it: unchanged if all of them stepped."""
        if not self.gauss_seidel:
            return None
        order = list(self.system.components)
        connections = [self.system.connections[n] for n in op.connections]
        single_rate = {n for n, c in self.system.components.items() if c.step_multiple == 1}
        if op.component in single_rate and all(
                c.source in self.system.state_outputs and c.source[0] in single_rate
                and order.index(c.source[0]) < order.index(op.component) for c in connections):
            return {op.component} | {c.source[0] for c in connections}
        return None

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
        everyone = set(order)
        multi_rate = any(m > 1 for m in self.multiples.values())
        stepped = set()  # the components that stepped in the last macro step
        real_time = self.system.real_time
        hardware = {n for n, c in self.system.components.items() if c.real_time}
        self.hardware_steps = {name: [] for name in hardware}
        self.link_figures = {name: {output: [] for output in LINK_OUTPUTS if output in self.slaves[name].variables}
                             for name in hardware}
        wall_start = time.perf_counter()
        for k in range(total + 1):
            self.step_index = k
            t = self._time(k)
            if self.interrupted.is_set():
                raise KeyboardInterrupt
            if real_time:
                wall_start = self._pace(wall_start, k)
            active = {n for n in order if k % self.multiples[n] == 0} if multi_rate else everyone
            if self.events and self.events[0][0] <= t + 1e-9 * scenario.step:
                stepped = stepped - self._apply_events(t)
            for component, writer, signals in self.signals:
                if component in active:
                    writer([signal(t) for signal in signals])
            for members, redundant_after, op in self.plan:
                if (not multi_rate or members & active) and not (redundant_after and redundant_after <= stepped):
                    op(t)
            if k % decimation == 0 or k == total:
                row = self._record_row()
                recorder.record(t, row)
                history.record(t, row)
            if k == total:
                break
            stepped = active
            for name in order:
                if name not in active:
                    continue
                write, read = (None, None) if jacobi else self.gauss_seidel[name]
                if write:
                    write(t)
                if name in hardware:
                    started = time.perf_counter()
                    self.slaves[name].step(min(self.multiples[name], total - k) * scenario.step)
                    self.hardware_steps[name].append(time.perf_counter() - started)
                    for output, values in self.link_figures[name].items():
                        values.append(self.slaves[name].get(output))
                else:
                    self.slaves[name].step(min(self.multiples[name], total - k) * scenario.step)
                if read:
                    read(t + scenario.step)
            progress.update(k + 1, self._time(k + 1))

    def _pace(self, wall_start, k):
        """Wait for macro step k's moment on the wall clock; count a late start and, by the
        overrun policy, go on (warn: late steps follow back to back until the loop catches up),
        give up the missed slots (skip: the schedule moves on to the next slot, so the simulated
        time falls behind the wall clock by the skipped slots) or stop (abort).
        Returns the wall time of step 0 in the (possibly moved) schedule."""
        step = self.scenario.step
        lateness = time.perf_counter() - (wall_start + k * step)
        if lateness > 0.5 * step and k > 0:
            self.missed_deadlines += 1
            if self.scenario.overrun == "abort":
                raise RunError(f"macro step {k} (t={self._time(k):g} s) started {1000 * lateness:.1f} ms late: "
                               f"the loop cannot keep up with the wall clock; use a longer step")
            if self.scenario.overrun == "skip":
                slots = math.ceil(lateness / step)
                self.skipped_slots += slots
                wall_start += slots * step
                lateness -= slots * step
        if lateness < 0:
            time.sleep(-lateness)
        return wall_start

    def _apply_events(self, t):
        """Apply the events due at ``t``; returns the components they touched."""
        touched = set()
        while self.events and self.events[0][0] <= t + 1e-9 * self.scenario.step:
            _, values = self.events.pop(0)
            for (component, variable), value in values.items():
                self.slaves[component].set({variable: value})
                touched.add(component)
        return touched

    def _non_finite(self, keys, values, t):
        for key, value in zip(keys, values):
            if not math.isfinite(value):
                raise RunError(f"{key[0]}: output {key[1]} is {value} at t={t:g} s")

    def _solve_loop(self, loop: Loop, writes, reads, t):
        """Fixed-point iteration at a communication point, each pass from the same FMU states."""
        keys = loop.outputs
        slaves = [self.slaves[name] for name in loop.components]
        snapshots = [slave.get_state() for slave in slaves]
        tolerance = self.scenario.loop_tolerance
        try:
            for key in keys:
                self.cache.setdefault(key, 0.0)
            for _ in range(self.scenario.max_iterations):
                previous = [self.cache[key] for key in keys]
                for write in writes:
                    write(t)
                for read in reads:
                    read(t)
                change = max(abs(self.cache[key] - old) / (1.0 + abs(self.cache[key]))
                             for key, old in zip(keys, previous))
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
        for op in self.record_ops:
            op(None)
        cache = self.cache
        return [cache[key] for key in self.record_keys]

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
            same_unit = bool(x) and len(signals) == 1 and self.system.unit(*x) == self.system.unit(*signals[0])
            plot_signals(columns[x] if x else history.times,
                         {f"{c}.{v}": columns[(c, v)] for c, v in signals}, units, path, title=title,
                         x_label=f"{x[0]}.{x[1]} [{self.system.unit(*x)}]" if x else "time [s]",
                         equal_aspect=same_unit)
            plots.append(path)
        return plots

    def _real_time_summary(self):
        if not self.system.real_time:
            return None
        return _real_time_summary_of(self.hardware_steps, self.link_figures, self.missed_deadlines,
                                      self.skipped_slots)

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
            "step_loop_time_s": self.loop_seconds,
            "fmu_call_time_s": in_fmus,
            "master_time_s": self.loop_seconds - fmu_total,
            "warnings": self.system.warnings,
            "real_time": self._real_time_summary(),
            "files": {"csv": "result.csv", "plots": [p.name for p in plots]},
            "versions": {"singletrack": _version(), "fmpy": fmpy.__version__,
                         "pythonfmu": pythonfmu.__version__, "numpy": np.__version__,
                         "python": platform.python_version()},
            "document": self.scenario.document,
        }


def _real_time_summary_of(steps: dict, link_figures: dict, missed: int, skipped: int):
    """Per hardware component: its doStep's wall time and what its link outputs report
    (LINK_OUTPUTS): median, 95th percentile, maximum, in ms."""
    def stats(prefix, seconds):
        values = np.array(seconds) * 1000.0
        return {f"{prefix}_median_ms": float(np.median(values)), f"{prefix}_p95_ms": float(np.percentile(values, 95)),
                f"{prefix}_max_ms": float(values.max())}
    figures = {}
    for name, durations in steps.items():
        if durations:
            figures[name] = {"steps": len(durations), **stats("step_time", durations)}
            for output, values in link_figures.get(name, {}).items():
                if values:
                    figures[name].update(stats(LINK_OUTPUTS[output], values))
    return {"missed_deadlines": missed, "skipped_slots": skipped, "components": figures}


def _version():
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("singletrack")
    except PackageNotFoundError:
        return "unknown"
