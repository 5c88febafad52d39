"""The co-simulation algorithm: how a communication point is resolved and how the
components step (libcosim's "algorithm"; the execution hands it the FMU instances).

At a communication point outputs are read and connected inputs written in dependency
order (:mod:`cosim.graph`'s plan), algebraic loops iterated to a fixed point with
rollback. Then the components step from t: all from the values at t (Jacobi), or one
after another in scenario order, each taking the outputs of those stepped before it
(Gauss-Seidel). A component with ``step_multiple`` m takes part only every m-th macro
step, with a step of m macro steps; in between its inputs and outputs hold.

The plan is compiled once into closures over ready-made FMI accessors: the step loop
allocates no arrays and looks nothing up by name.
"""

import math

from .errors import UserError
from .graph import Loop, Read, Write


class AlgorithmError(UserError):
    """The algorithm cannot go on (a non-finite output, a loop that does not converge)."""


class FixedStepAlgorithm:
    """Jacobi or Gauss-Seidel with fixed macro steps, step multiples and loop iteration."""

    def __init__(self, system, slaves: dict):
        self.system, self.slaves = system, slaves
        scenario = system.scenario
        self.step_size, self.jacobi = scenario.step, scenario.algorithm == "jacobi"
        self.loop_tolerance, self.max_iterations = scenario.loop_tolerance, scenario.max_iterations
        self.cache: dict = {}  # (component, variable) -> latest value
        self.order = list(system.components)
        self.multiples = {name: c.step_multiple for name, c in system.components.items()}
        self.multi_rate = any(m > 1 for m in self.multiples.values())
        self.everyone = set(self.order)
        self.gauss_seidel = {} if self.jacobi else self._gauss_seidel_io()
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

    def active(self, k: int) -> set:
        """The components that take part in macro step ``k``."""
        return {n for n in self.order if k % self.multiples[n] == 0} if self.multi_rate else self.everyone

    def communicate(self, t: float, active: set, unchanged: set):
        """Resolve the communication point at ``t``; ``unchanged`` holds the components whose
        outputs nothing touched since their own last step (their reads may be skipped)."""
        multi_rate = self.multi_rate
        for members, redundant_after, op in self.plan:
            if (not multi_rate or members & active) and not (redundant_after and redundant_after <= unchanged):
                op(t)

    def step(self, k: int, t: float, active: set, total: int):
        """Step the ``active`` components from ``t`` (never past macro step ``total``)."""
        for name in self.order:
            if name not in active:
                continue
            write, read = self.gauss_seidel.get(name, (None, None))
            if write:
                write(t)
            self.slaves[name].step(min(self.multiples[name], total - k) * self.step_size, t)
            if read:
                read(t + self.step_size)

    # --- compiling the plan -----------------------------------------------------------------

    def _read_op(self, component, variables, check=True):
        """A function reading outputs of ``component`` into the cache (and checking them)."""
        read, keys, cache = self.slaves[component].reader(variables), [(component, v) for v in variables], self.cache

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
            io[name] = (self._write_op(name, before) if before else None,
                        self._read_op(name, sorted(later)) if later else None)
        return io

    def _read_redundant_after(self, op: Read):
        """Gauss-Seidel reads outputs without feedthrough right after a component's step; at
        the next communication point they are unchanged: the components to have stepped."""
        if self.gauss_seidel.get(op.component, (None, None))[1] is not None and \
                all((op.component, v) in self.system.state_outputs for v in op.variables):
            return {op.component}
        return None

    def _write_redundant_after(self, op: Write):
        """Gauss-Seidel wrote these inputs just before the target's step, from outputs without
        feedthrough of components stepped before it: unchanged if all of them stepped."""
        if self.jacobi:
            return None
        connections = [self.system.connections[n] for n in op.connections]
        single_rate = {n for n, m in self.multiples.items() if m == 1}
        if op.component in single_rate and all(
                c.source in self.system.state_outputs and c.source[0] in single_rate
                and self.order.index(c.source[0]) < self.order.index(op.component) for c in connections):
            return {op.component} | {c.source[0] for c in connections}
        return None

    def _solve_loop(self, loop: Loop, writes, reads, t):
        """Fixed-point iteration at a communication point, each pass from the same FMU states."""
        keys = loop.outputs
        slaves = [self.slaves[name] for name in loop.components]
        snapshots = [slave.get_state() for slave in slaves]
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
                for slave, snapshot in zip(slaves, snapshots):
                    slave.set_state(snapshot)
            raise AlgorithmError(f"algebraic loop {' -> '.join(loop.cycle)} did not converge to "
                                 f"{self.loop_tolerance:g} in {self.max_iterations} iterations at t={t:g} s")
        finally:
            for slave, snapshot in zip(slaves, snapshots):
                slave.free_state(snapshot)


def _non_finite(keys, values, t):
    for key, value in zip(keys, values):
        if not math.isfinite(value):
            raise AlgorithmError(f"{key[0]}: output {key[1]} is {value} at t={t:g} s")
