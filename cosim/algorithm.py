"""The co-simulation algorithm: how a communication point is resolved and how the
components step (libcosim's "algorithm").

At a communication point outputs are read and connected inputs written in dependency
order (:mod:`cosim.graph`'s plan), algebraic loops iterated to a fixed point with
rollback. Then the components step from t: all from the values at t (Jacobi), or one
after another in scenario order, each taking the outputs of those stepped before it
(Gauss-Seidel). A component with ``step_multiple`` m takes part only every m-th macro
step, with a step of m macro steps; in between its inputs and outputs hold.

The algorithm sees a component only through :class:`Component`'s operations. The plan is
compiled once into closures over them, and those into one flat program per phase of the
step multiples (the macro step's index modulo their least common multiple): the step
loop runs a list of calls and looks nothing up by name.
"""

import math
from typing import Protocol

from .errors import UserError
from .graph import Loop, Read, Write

MAX_PHASES = 4096  # more phases than this (step multiples without a small common multiple): not compiled


class AlgorithmError(UserError):
    """The algorithm cannot go on (a non-finite output, a loop that does not converge)."""


class Component(Protocol):
    """What the algorithm needs of a component (:class:`cosim.slave.FmuSlave` provides it)."""

    def reader(self, names: list): ...  # a function returning the values of ``names``
    def writer(self, names: list): ...  # a function setting ``names`` to the values it is given
    def step(self, step_size: float, at: float): ...
    def get_state(self): ...
    def set_state(self, snapshot): ...
    def free_state(self, snapshot): ...


class FixedStepAlgorithm:
    """Jacobi or Gauss-Seidel with fixed macro steps, step multiples and loop iteration."""

    def __init__(self, system, components: dict, total_steps: int):
        self.system, self.components, self.total_steps = system, components, total_steps
        scenario = system.scenario
        self.step_size, self.jacobi = scenario.step, scenario.algorithm == "jacobi"
        self.loop_tolerance, self.max_iterations = scenario.loop_tolerance, scenario.max_iterations
        self.cache: dict = {}  # (component, variable) -> latest value
        self.order = list(system.components)
        self.multiples = {name: c.step_multiple for name, c in system.components.items()}
        self.phases = math.lcm(*self.multiples.values())
        # per component: its Gauss-Seidel (write, read) ops, and the connections the write sets
        self.gauss_seidel, self.gauss_seidel_writes = ({}, {}) if self.jacobi else self._gauss_seidel_io()
        recorded = set(system.record)
        # (components the op belongs to, components whose last step makes it redundant, whether
        # a Gauss-Seidel write overwrites it before anything reads what it sets, op)
        self.plan = []
        for op in system.plan:
            if isinstance(op, Read):
                self.plan.append(({op.component}, self._read_redundant_after(op), False,
                                  self._read_op(op.component, op.variables)))
            elif isinstance(op, Write):
                overwritten = op.final and self._written_before_step(op) \
                    and not any(system.connections[n].target in recorded for n in op.connections)
                self.plan.append(({op.component}, self._write_redundant_after(op), overwritten,
                                  self._write_op(op.component, op.connections)))
            else:
                self.plan.append((set(op.components), None, False, self._loop_op(op)))
        self.stepping = {name: self._step_op(name) for name in self.order}
        self._programs: dict = {}  # phase -> (communication point ops, step ops, stepping components)
        self._stepped: set = set()  # the components the last macro step stepped

    def active(self, k: int) -> set:
        """The components that take part in macro step ``k`` (the compiled program's set: do
        not change it)."""
        return self._program(k)[2]

    def _taking_part(self, k: int) -> set:
        return {n for n in self.order if k % self.multiples[n] == 0}

    def communicate(self, k: int, t: float, touched: set):
        """Resolve the communication point of macro step ``k`` at ``t``; ``touched`` holds the
        components whose variables something outside the connections set since the last step."""
        if k and not touched and k < self.total_steps:
            ops = self._program(k)[0]
        else:  # the first, a touched or the last point (no step overwrites its writes)
            ops = self._point_ops(self.active(k), self._stepped - touched, last=k == self.total_steps)
        for op in ops:
            op(t)

    def step(self, k: int, t: float):
        """Step the components that take part in macro step ``k`` from ``t``."""
        _, ops, self._stepped = self._program(k)
        for op in ops:
            op(k, t)

    def _program(self, k: int):
        """(point ops, step ops, stepping components) of macro step ``k``, the step before it
        having run as usual; compiled once per phase."""
        phase = k % self.phases
        program = self._programs.get(phase)
        if program is None:
            active = self._taking_part(phase)
            program = (self._point_ops(active, self._taking_part(phase - 1)),
                       [self.stepping[name] for name in self.order if name in active], active)
            if self.phases <= MAX_PHASES:
                self._programs[phase] = program
        return program

    def _point_ops(self, active: set, unchanged: set, last: bool = False) -> list:
        """The plan's ops a point runs: those of active components, less the reads and writes
        that ``unchanged`` (components that stepped last, untouched since) make redundant and,
        but at the ``last`` point, the writes (of inputs nobody reads or records there) that
        the step's Gauss-Seidel writes overwrite."""
        return [op for members, redundant_after, overwritten, op in self.plan
                if members & active and not (overwritten and not last)
                and not (redundant_after and redundant_after <= unchanged)]

    # --- compiling the plan -----------------------------------------------------------------

    def _step_op(self, name):
        """A function stepping ``name`` in macro step k from t, with its Gauss-Seidel I/O
        (never past the last macro step)."""
        write, read = self.gauss_seidel.get(name, (None, None))
        step, multiple, size, total = self.components[name].step, self.multiples[name], self.step_size, \
            self.total_steps

        def op(k, t):
            if write:
                write(t)
            step(min(multiple, total - k) * size, t)
            if read:
                read(t + size)
        return op

    def _read_op(self, component, variables, check=True):
        """A function reading outputs of ``component`` into the cache (and checking them)."""
        read, keys, cache = self.components[component].reader(variables), [(component, v) for v in variables], \
            self.cache

        def op(t):
            values = read()
            if check and not math.isfinite(sum(values)):
                _non_finite(keys, values, t)
            cache.update(zip(keys, values))
        return op

    def record_op(self, component, variables):
        """A function reading variables that are not outputs (states, parameters) into the cache."""
        return self._read_op(component, variables, check=False)

    def _write_op(self, component, numbers):
        """A function writing connected inputs of ``component`` from the cache (Integer and
        Boolean inputs take their source's value unchanged)."""
        connections = [self.system.connections[n] for n in numbers]
        write = self.components[component].writer([c.target[1] for c in connections])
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
        later components and all its needed outputs without direct feedthrough (as ops), and the
        connections the write sets. A multi-rate component's outputs are read at its own
        communication points only."""
        system, position = self.system, {name: index for index, name in enumerate(self.order)}
        needed = system.needed_outputs()
        io, writes = {}, {}
        for name in self.order:
            if system.components[name].step_multiple > 1:
                continue
            before = [n for n, c in enumerate(system.connections)
                      if c.target[0] == name and position[c.source[0]] < position[name]
                      and system.components[c.source[0]].step_multiple == 1]
            later = {c.source[1] for c in system.connections
                     if c.source[0] == name and position[c.target[0]] > position[name]}
            later |= {v for c, v in needed if c == name and (c, v) in system.state_outputs}
            io[name] = (self._write_op(name, before) if before else None,
                        self._read_op(name, sorted(later)) if later else None)
            writes[name] = set(before)
        return io, writes

    def _read_redundant_after(self, op: Read):
        """Gauss-Seidel reads outputs without feedthrough right after a component's step; at
        the next communication point they are unchanged: the components to have stepped."""
        if self.gauss_seidel.get(op.component, (None, None))[1] is not None and \
                all((op.component, v) in self.system.state_outputs for v in op.variables):
            return {op.component}
        return None

    def _written_before_step(self, op: Write) -> bool:
        """Whether the target's Gauss-Seidel write sets all of these inputs before its step."""
        return set(op.connections) <= self.gauss_seidel_writes.get(op.component, set())

    def _write_redundant_after(self, op: Write):
        """Gauss-Seidel wrote these inputs just before the target's step, from outputs without
        feedthrough of components stepped before it: unchanged if all of them stepped."""
        connections = [self.system.connections[n] for n in op.connections]
        if self._written_before_step(op) and all(c.source in self.system.state_outputs for c in connections):
            return {op.component} | {c.source[0] for c in connections}
        return None

    def _solve_loop(self, loop: Loop, writes, reads, t):
        """Fixed-point iteration at a communication point, each pass from the same FMU states."""
        keys = loop.outputs
        members = [self.components[name] for name in loop.components]
        snapshots = [member.get_state() for member in members]
        try:
            for key in keys:
                self.cache.setdefault(key, 0.0)
            for _ in range(self.max_iterations):
                previous = [self.cache[key] for key in keys]
                for write in writes:
                    write(t)
                for read in reads:
                    read(t)
                change = max(abs(self.cache[key] - old) / (1.0 + abs(self.cache[key]))
                             for key, old in zip(keys, previous))
                if change <= self.loop_tolerance:
                    return
                for member, snapshot in zip(members, snapshots):
                    member.set_state(snapshot)
            raise AlgorithmError(f"algebraic loop {' -> '.join(loop.cycle)} did not converge to "
                                 f"{self.loop_tolerance:g} in {self.max_iterations} iterations at t={t:g} s")
        finally:
            for member, snapshot in zip(members, snapshots):
                member.free_state(snapshot)


def _non_finite(keys, values, t):
    for key, value in zip(keys, values):
        if not math.isfinite(value):
            raise AlgorithmError(f"{key[0]}: output {key[1]} is {value} at t={t:g} s")
