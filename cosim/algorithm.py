"""The co-simulation algorithm: how a communication point is resolved and how the
components step (libcosim's "algorithm").

At a communication point outputs are read and connected inputs written in dependency
order (:mod:`cosim.graph`'s plan), algebraic loops iterated to a fixed point with
rollback. Then the components step from t: all from the values at t (Jacobi), or one
after another in scenario order, each taking the outputs of those stepped before it
(Gauss-Seidel). A component with ``step_multiple`` m takes part only every m-th macro
step, with a step of m macro steps; in between its inputs and outputs hold.

The algorithm sees a component only through :class:`Component`'s operations. It writes
each kind of macro step as a flat Python function (:mod:`cosim.program`): one for the
communication point and one for the step, per phase of the step multiples (the macro
step's index modulo their least common multiple). Values move between the FMUs through
one list, a slot per connected or recorded variable after the point's time; the step loop
calls those functions and looks nothing up by name.
"""

import math
import time
from dataclasses import dataclass, field
from typing import Protocol

from .errors import LOGGED, UserError
from .fmi_types import kind_of
from .graph import Loop, Read, Write
from .program import Source

MAX_PHASES = 4096  # more phases than this (step multiples without a small common multiple): not kept by phase
TIME_SLOT = 0  # values[TIME_SLOT]: the time of the last point resolved; the recorded variables' slots follow


class AlgorithmError(UserError):
    """The algorithm cannot go on (a non-finite output, a loop that does not converge)."""


class Component(Protocol):
    """What the algorithm needs of a component (:class:`cosim.slave.FmuSlave` provides it)."""

    handle: object  # the instance, as the FMI functions take it
    do_step: object  # do_step(handle, t, h, no_set_prior) -> status (fmi2DoStep, or FMI 3.0's in a wrapper)
    value_counts: bool  # whether get/set calls take the number of values after the buffer (FMI 3.0)
    variables: dict  # name -> fmpy's model variable
    call_seconds: float  # time in its FMI calls, added to by the compiled functions
    last_step_seconds: float  # the last doStep's, kept for hardware components
    def calls(self, names: list, direction: str) -> list: ...  # FMI get/set calls, see FmuSlave.calls
    def failing(self, what: str, function: str): ...  # fail(t, mark, status) raises the call's error
    def get_state(self): ...
    def set_state(self, snapshot): ...
    def free_state(self, snapshot): ...


@dataclass
class _Op:
    """A read, write or loop of the plan as the algorithm runs it. At a point where its
    component stepped last and is untouched since (``unchanged``), it is left out if:
    ``redundant_after``: all of these components are unchanged (a Gauss-Seidel read or write
    did it already); ``held_sources`` (a write): none of these multi-rate sources takes part
    in this point, so what they gave last is what the target holds; ``refreshed`` (a read):
    the Gauss-Seidel read after the step covered it, and no write at this point before it
    set an input in ``depends_on``. ``overwritten``: a Gauss-Seidel write sets it again
    before anything reads it. ``sets``: the inputs it writes."""

    members: set  # the components it belongs to
    emit: object  # emit(source) writes its lines
    redundant_after: set | None = None
    overwritten: bool = False
    held_sources: set | None = None
    refreshed: bool = False
    depends_on: set = field(default_factory=set)
    sets: set = field(default_factory=set)


class FixedStepAlgorithm:
    """Jacobi or Gauss-Seidel with fixed macro steps, step multiples and loop iteration;
    ``timing`` times every FMI call (else only the steps of hardware components)."""

    def __init__(self, system, components: dict, total_steps: int, timing: bool = False):
        self.system, self.components, self.total_steps, self.timing = system, components, total_steps, timing
        scenario = system.scenario
        self.step_size, self.jacobi = scenario.step, scenario.algorithm == "jacobi"
        self.loop_tolerance, self.max_iterations = scenario.loop_tolerance, scenario.max_iterations
        self.values: list = [scenario.start]  # the point's time, then each connected or recorded variable's value
        self.slots: dict = {}  # (component, variable) -> its slot in values; the recorded ones first
        for key in system.record:
            self.slot(key)
        self.order = list(system.components)
        self.multiples = {name: c.step_multiple for name, c in system.components.items()}
        self.phases = math.lcm(*self.multiples.values())
        # per component: its Gauss-Seidel (connections written before its step, outputs read after)
        self.gauss_seidel = {} if self.jacobi else self._gauss_seidel_io()
        recorded = set(system.record)
        self.plan = []
        for op in system.plan:
            if isinstance(op, Read):
                self.plan.append(_Op({op.component}, self._read_emitter(op), redundant_after=self._read_redundant_after(op),
                                     refreshed=self._read_refreshed(op), depends_on=self._inputs_of(op)))
            elif isinstance(op, Write):
                overwritten = op.final and self._written_before_step(op) \
                    and not any(system.connections[n].target in recorded for n in op.connections)
                self.plan.append(_Op({op.component}, self._write_emitter(op),
                                     redundant_after=self._write_redundant_after(op), overwritten=overwritten,
                                     held_sources=self._held_sources(op), sets=self._targets(op.connections)))
            else:
                self.plan.append(_Op(set(op.components), self._loop_emitter(op), sets=self._targets(op.connections)))
        self._programs: dict = {}  # phase -> (point function, step function, stepping components)
        self._functions: dict = {}  # what a function does -> the compiled function

    def slot(self, key: tuple) -> int:
        """The slot of (component, variable) in :attr:`values` (a new one starts at 0.0)."""
        if key not in self.slots:
            self.slots[key] = len(self.values)
            self.values.append(0.0)
        return self.slots[key]

    def latest(self, key: tuple):
        """The value of (component, variable) as last read."""
        return self.values[self.slots[key]]

    def active(self, k: int) -> set:
        """The components that take part in macro step ``k`` (the compiled program's set: do
        not change it)."""
        return self._program(k)[2]

    def _taking_part(self, k: int) -> set:
        return {n for n in self.order if k % self.multiples[n] == 0}

    def program(self, k: int, touched: set):
        """(point function, step function, stepping components) of macro step ``k``;
        ``touched`` holds the components whose variables something outside the connections
        set since the last step. The functions resolve the point at t (``point(t)``) and step
        from it (``step(k, t)``)."""
        program = self._programs.get(k % self.phases) or self._program(k)
        if not k or touched or k == self.total_steps:  # the first, a touched or the last point
            stepped = self._taking_part(k - 1) if k else set()
            program = (self._point_function(program[2], stepped - touched, last=k == self.total_steps),
                       *program[1:])
        return program

    def programs_by_phase(self) -> list | None:
        """:meth:`program` of every phase, for the points that are not the first, the last or
        touched (None if there are more than :data:`MAX_PHASES` phases)."""
        if self.phases > MAX_PHASES:
            return None
        return [self._program(phase) for phase in range(self.phases)]

    def write_point(self, source: Source, phase: int):
        """Write into ``source`` what ``program``'s point function does at a point of ``phase``
        that is not the first, the last or touched (t and k given), ``mark`` first."""
        source.add(f"mark = {source.bind(LOGGED, 'logged')}[0]")
        source.held.clear()
        self._write_point(source, self._taking_part(phase), self._taking_part(phase - 1))

    def write_step(self, source: Source, phase: int):
        """Write into ``source``, after :meth:`write_point`, what the step function of ``phase`` does."""
        self._write_step(source, self._taking_part(phase))

    def record_function(self, component, variables):
        """A function of t reading variables that are not outputs (states, parameters) into
        their slots."""
        source = self._source("record", "t")
        self._emit_read(source, component, variables, "t", check=False)
        return source.compile()

    def _program(self, k: int):
        """(point function, step function, stepping components) of macro step ``k``, the step
        before it having run as usual; made once per phase."""
        phase = k % self.phases
        program = self._programs.get(phase)
        if program is None:
            active = self._taking_part(phase)
            program = (self._point_function(active, self._taking_part(phase - 1)), self._step_function(active), active)
            if self.phases <= MAX_PHASES:
                self._programs[phase] = program
        return program

    def _point_function(self, active: set, unchanged: set, last: bool = False):
        """The function of t resolving a point with :meth:`_point_ops`."""
        key = ("point", frozenset(active), frozenset(unchanged), last)
        if key not in self._functions:
            source = self._source("point", "t")
            self._write_point(source, active, unchanged, last)
            self._functions[key] = source.compile()
        return self._functions[key]

    def _write_point(self, source, active: set, unchanged: set, last: bool = False):
        source.add(f"{source.bind(self.values, 'values')}[{TIME_SLOT}] = t")
        for emit in self._point_ops(active, unchanged, last):
            emit(source)

    def _point_ops(self, active: set, unchanged: set, last: bool = False) -> list:
        """The plan's ops (emitters) a point runs: those of active components, less the reads
        and writes that ``unchanged`` (components that stepped last, untouched since) make
        redundant (:class:`_Op`'s rules) and, but at the ``last`` point, the writes (of inputs
        nobody reads or records there) that the step's Gauss-Seidel writes overwrite."""
        ops, written = [], set()
        for op in self.plan:
            component = next(iter(op.members))
            if not op.members & active or (op.overwritten and not last) \
                    or (op.redundant_after and op.redundant_after <= unchanged) \
                    or (op.held_sources and not op.held_sources & active and component in unchanged) \
                    or (op.refreshed and component in unchanged and not op.depends_on & written):
                continue
            ops.append(op.emit)
            written |= op.sets
        return ops

    def _step_function(self, active: set):
        """The function of (k, t) stepping the ``active`` components from t, in order, each
        with its Gauss-Seidel I/O (never past the last macro step)."""
        key = ("step", frozenset(active))
        if key not in self._functions:
            source = self._source("step", "k, t")
            self._write_step(source, active)
            self._functions[key] = source.compile()
        return self._functions[key]

    def _write_step(self, source, active: set):
        for name in self.order:
            if name in active:
                self._emit_step(source, name)

    # --- writing the functions ------------------------------------------------------------------
    # Each FMI call: a status worse than a warning (> 1) raises the component's error, explained
    # by the messages logged since ``mark``. Timed into the component's call_seconds: every call
    # with ``timing``, else a hardware component's steps (its figures show each step's time).

    @staticmethod
    def _source(name: str, parameters: str) -> Source:
        source = Source(name, parameters)
        source.add(f"mark = {source.bind(LOGGED, 'logged')}[0]")
        return source

    def _emit_call(self, source, name, function, arguments: str, what: str, at: str, step: bool = False):
        """One FMI ``function`` of component ``name``, called with its instance and ``arguments``."""
        slave = self.components[name]
        call = f"status = {source.bind(function, 'fmi')}({source.bind(slave.handle, 'instance')}, {arguments})"
        hardware = step and self.system.components[name].real_time
        if not (self.timing or hardware):
            source.add(call)
        else:
            clock, component = source.bind(time.perf_counter, "clock"), source.bind(slave, "component")
            source.add(f"started = {clock}()")
            source.add(call)
            source.add(f"{component}.last_step_seconds = seconds = {clock}() - started" if hardware
                       else f"seconds = {clock}() - started")
            source.add(f"{component}.call_seconds += seconds")
        source.add(f"if status > 1: {source.bind(slave.failing(what, function.__name__), 'fail')}({at}, mark, status)")

    def _emit_read(self, source, component, variables, at: str, check: bool = True):
        """Read outputs of ``component`` into their slots; non-finite Reals fail (``check``)."""
        slave, values = self.components[component], source.bind(self.values, "values")
        what, reals = "reading " + ", ".join(variables), []
        for function, references, buffer, positions in slave.calls(variables, "Get"):
            data = source.bind(buffer, "buffer")
            self._emit_call(source, component, function, _value_arguments(source, slave, references, buffer,
                                                                         len(positions)), what, at)
            names = [source.local() for _ in positions]
            for index, (name, position) in enumerate(zip(names, positions)):
                slot = self.slot((component, variables[position]))
                source.add(f"{values}[{slot}] = {name} = {data}[{index}]")  # indexed: unpacking a ctypes array is 5x slower
                source.held[slot] = name  # later writes in the function take the local
                if kind_of(slave.variables[variables[position]]) == "Real":
                    reals.append(name)
        if check and reals:  # x - x is 0.0 for a finite x, nan for an infinite or nan one
            keys = [(component, v) for v in variables]
            slots = [self.slots[key] for key in keys]
            failing = source.bind(lambda t: _non_finite(keys, [self.values[s] for s in slots], t), "non_finite")
            source.add(f"if {' + '.join(f'{n} - {n}' for n in reals)}: {failing}({at})")

    def _emit_write(self, source, component, numbers, at: str = "t"):
        """Write connected inputs of ``component`` from their sources' slots (Integer and
        Boolean inputs take their source's value unchanged; gain and offset where not 1, 0)."""
        connections = [self.system.connections[n] for n in numbers]
        slave, values = self.components[component], source.bind(self.values, "values")
        targets = [c.target[1] for c in connections]
        for function, references, buffer, positions in slave.calls(targets, "Set"):
            data = source.bind(buffer, "buffer")
            for index, position in enumerate(positions):
                connection = connections[position]
                slot = self.slot(connection.source)
                value = source.held.get(slot, f"{values}[{slot}]")
                if connection.target_type == "Real" and connection.gain != 1:
                    value += f" * {float(connection.gain)!r}"
                if connection.target_type == "Real" and connection.offset != 0:
                    value += f" + {float(connection.offset)!r}"
                source.add(f"{data}[{index}] = {value}")
            self._emit_call(source, component, function, _value_arguments(source, slave, references, buffer,
                                                                         len(positions)), "setting " + ", ".join(targets), at)

    def _emit_step(self, source, name):
        """Step ``name`` from t: min(multiple, steps left) macro steps; Gauss-Seidel writes
        before, reads after."""
        before, after = self.gauss_seidel.get(name, ((), ()))
        if before:
            self._emit_write(source, name, before)
        slave, multiple = self.components[name], self.multiples[name]
        size = repr(self.step_size) if multiple == 1 else f"min({multiple}, {self.total_steps} - k) * {self.step_size!r}"
        self._emit_call(source, name, slave.do_step, f"t, {size}, 1", "doStep", "t", step=True)
        if after:
            self._emit_read(source, name, after, f"t + {self.step_size!r}")

    def _loop_emitter(self, loop: Loop):
        """The emitter of an algebraic loop: a call of its solver, which runs a function
        writing the loop's connections and reading its outputs until they settle."""
        writes, reads = {}, {}
        for number in loop.connections:
            writes.setdefault(self.system.connections[number].target[0], []).append(number)
        for component, variable in loop.outputs:
            reads.setdefault(component, []).append(variable)
        source = self._source("loop", "t")
        for component, numbers in writes.items():
            self._emit_write(source, component, numbers)
        for component, variables in reads.items():
            self._emit_read(source, component, variables, "t")
        resolve = source.compile()

        def emit(source):
            source.add(f"{source.bind(lambda t: self._solve_loop(loop, resolve, t), 'loop')}(t)")
            source.held.clear()  # the loop sets slots behind the function's back
        return emit

    # --- the plan's analysis ---------------------------------------------------------------------

    def _read_emitter(self, op: Read):
        return lambda source: self._emit_read(source, op.component, op.variables, "t")

    def _write_emitter(self, op: Write):
        return lambda source: self._emit_write(source, op.component, op.connections)

    def _gauss_seidel_io(self):
        """Per component, in stepping order: the connections it takes from components stepped
        before it in the same macro step (written before its step), and the outputs read
        after its step: those that feed later components and all its needed outputs without
        direct feedthrough. A multi-rate component's outputs are read at its own
        communication points only. A component read after its step anyway is read there for
        its other needed outputs too: at the next point they are current unless an input they
        depend on changed."""
        system, position = self.system, {name: index for index, name in enumerate(self.order)}
        needed = system.needed_outputs()
        io = {}
        for name in self.order:
            if system.components[name].step_multiple > 1:
                continue
            before = [n for n, c in enumerate(system.connections)
                      if c.target[0] == name and position[c.source[0]] < position[name]
                      and system.components[c.source[0]].step_multiple == 1]
            later = {c.source[1] for c in system.connections
                     if c.source[0] == name and position[c.target[0]] > position[name]}
            later |= {v for c, v in needed if c == name and (c, v) in system.state_outputs}
            if later:
                later |= {v for c, v in needed if c == name}
            io[name] = (before, sorted(later))
        return io

    def _read_redundant_after(self, op: Read):
        """Gauss-Seidel reads outputs without feedthrough right after a component's step; at
        the next communication point they are unchanged: the components to have stepped."""
        if self.gauss_seidel.get(op.component, ((), ()))[1] and \
                all((op.component, v) in self.system.state_outputs for v in op.variables):
            return {op.component}
        return None

    def _read_refreshed(self, op: Read) -> bool:
        """Whether the Gauss-Seidel read after the component's step covers these outputs, and
        no signal drives an input they depend on (a signal's value changes at the point)."""
        after = self.gauss_seidel.get(op.component, ((), ()))[1]
        return set(op.variables) <= set(after) and not self._inputs_of(op) & {key for key, _ in self.system.signals}

    def _inputs_of(self, op: Read) -> set:
        """The inputs the outputs of a read depend on directly."""
        return set().union(*(self.system.inputs_of[(op.component, v)] for v in op.variables))

    def _held_sources(self, op: Write):
        """The source components of a write to a component stepping every macro step, if all
        of them have step multiples: their outputs change only at their own points."""
        system = self.system
        sources = {system.connections[n].source[0] for n in op.connections}
        if self.multiples[op.component] == 1 and all(self.multiples[c] > 1 for c in sources):
            return sources
        return None

    def _targets(self, numbers) -> set:
        return {self.system.connections[n].target for n in numbers}

    def _written_before_step(self, op: Write) -> bool:
        """Whether the target's Gauss-Seidel write sets all of these inputs before its step."""
        return set(op.connections) <= set(self.gauss_seidel.get(op.component, ((), ()))[0])

    def _write_redundant_after(self, op: Write):
        """Gauss-Seidel wrote these inputs just before the target's step, from outputs without
        feedthrough of components stepped before it: unchanged if all of them stepped."""
        connections = [self.system.connections[n] for n in op.connections]
        if self._written_before_step(op) and all(c.source in self.system.state_outputs for c in connections):
            return {op.component} | {c.source[0] for c in connections}
        return None

    def _solve_loop(self, loop: Loop, resolve, t):
        """Fixed-point iteration at a communication point, each pass from the same FMU states."""
        values, slots = self.values, [self.slot(key) for key in loop.outputs]
        members = [self.components[name] for name in loop.components]
        snapshots = [member.get_state() for member in members]
        try:
            for _ in range(self.max_iterations):
                previous = [values[s] for s in slots]
                resolve(t)
                change = max(abs(values[s] - old) / (1.0 + abs(values[s])) for s, old in zip(slots, previous))
                if change <= self.loop_tolerance:
                    return
                for member, snapshot in zip(members, snapshots):
                    member.set_state(snapshot)
            raise AlgorithmError(f"algebraic loop {' -> '.join(loop.cycle)} did not converge to "
                                 f"{self.loop_tolerance:g} in {self.max_iterations} iterations at t={t:g} s")
        finally:
            for member, snapshot in zip(members, snapshots):
                member.free_state(snapshot)


def _value_arguments(source, slave, references, buffer, count: int) -> str:
    """A get or set call's arguments after the instance: references, count, buffer (and the
    count of values again in FMI 3.0)."""
    arguments = f"{source.bind(references, 'references')}, {count}, {source.bind(buffer, 'buffer')}"
    return arguments + f", {count}" if slave.value_counts else arguments


def _non_finite(keys, values, t):
    for key, value in zip(keys, values):
        if not math.isfinite(value):
            raise AlgorithmError(f"{key[0]}: output {key[1]} is {value} at t={t:g} s")
