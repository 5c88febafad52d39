"""The execution (libcosim's word): owns the FMU instances and the clock, and runs a
checked :class:`~cosim.system.System` macro step by macro step.

Macro step k at time t: a real-time timer waits for t on the wall clock; the manipulators
(events, signals) apply; the algorithm resolves the communication point; the observers
see the recorded row; the algorithm steps the components. :meth:`Execution.step` is one
such step, so a caller can drive the clock itself (the twin does, from the wall clock);
:meth:`Execution.run` makes them all. The loop is written out for the run when it
initialises (:meth:`Execution._loop_function`), as the algorithm's points and steps are.
"""

import contextlib
import threading

from .algorithm import TIME_SLOT, FixedStepAlgorithm
from .errors import ConditionFailed
from .manipulators import Events, Signals
from .program import Source
from .slave import FmuError, open_slave
from .system import System
from .timer import RealTimeTimer


_NOTHING = frozenset()  # no component touched


class Interrupted(Exception):
    """The run was asked to stop (Ctrl-C, SIGTERM) and stopped between two macro steps."""


class Execution:
    """One run of ``system``: ``start_values`` per component (default: the system's),
    ``observers`` seeing it; ``unzip_dirs`` per component spare extracting the FMUs again;
    ``timing`` times every FMI call of the step loop (else only hardware components' steps);
    ``say(text)`` shows the messages below error a hardware component logs, as they come
    (its own words to the person at the hardware, such as the end of the run ahead)."""

    def __init__(self, system: System, start_values: dict | None = None, observers=(),
                 unzip_dirs: dict | None = None, timing: bool = False, say=None):
        self.system = system
        self.scenario = system.scenario
        self.start_values = start_values or {n: c.start_values for n, c in system.components.items()}
        self.observers = list(observers)
        self.unzip_dirs = unzip_dirs or {}
        self.timing = timing
        self.say = say
        self.slaves: dict = {}
        self.step_index = 0  # the next macro step
        self.interrupted = threading.Event()  # set from a signal handler: stop at the next step
        self.timer = RealTimeTimer(self.scenario.step, self.scenario.start, self.scenario.overrun) \
            if system.real_time else None
        self.algorithm = None
        self.record_keys = list(system.record)

    @property
    def time(self) -> float:
        """The time of the next communication point."""
        return self.scenario.start + self.step_index * self.scenario.step

    def initialize(self):
        """Instantiate and initialise every FMU, telling each the stop time (none for a run
        until interrupted); compile the algorithm and the manipulators."""
        stop = None if self.scenario.until_interrupted else self.scenario.stop
        for name, component in self.system.components.items():
            try:
                self.slaves[name] = open_slave(component.path, instance_name=name, model=component.model,
                                               unzip_dir=self.unzip_dirs.get(name))
                if component.real_time and self.say is not None:
                    self.slaves[name].log.show(lambda text, name=name: self.say(f"{name}: {text}"))
                self.slaves[name].initialize(self.scenario.start, self.start_values[name], stop)
            except FmuError as error:  # did not load, or refused the scenario's values: say where
                spec = self.scenario.components.get(name)
                error.text = f"{spec.where if spec else self.scenario.origin}: {error.text}"
                raise
        self.algorithm = FixedStepAlgorithm(self.system, self.slaves, self.scenario.steps, self.timing)
        self.manipulators = [m for m in (Events(self.system.events, self.slaves, self.scenario.step),
                                         Signals(self.system.signals, self.slaves)) if m]
        self._compile_record()
        self._touched = set()  # components set from outside since the last step (see set())
        self._loop = self._loop_function()
        return self

    def run(self, step_finished=None) -> bool:
        """Every macro step to the scenario's stop; False if ``step_finished`` ended it (see
        :meth:`step`)."""
        return self._advance(self.scenario.steps + 1 - self.step_index, step_finished)

    def step(self, step_finished=None) -> bool:
        """Macro step ``step_index``: the communication point at its time t, then the step from
        it (the last communication point has no step after it). ``step_finished(t, execution)``,
        called once a point before the last is resolved and recorded, ends the run there,
        before the step, by returning False (fmpy's callback, called at the point a step
        starts from rather than after the step; :meth:`latest` reads the point's values).
        Returns False then."""
        if self.step_index > self.scenario.steps:
            raise RuntimeError(f"the run is at its stop time {self.scenario.stop:g} s already")
        return self._advance(1, step_finished)

    def _advance(self, count: int, step_finished) -> bool:
        """Make ``count`` macro steps (see :meth:`step`)."""
        end = self.step_index + count
        while self.step_index < end:  # the loop returns early after a step the callback touched
            if not self._loop(self, self.step_index, end, step_finished):
                return False
        return True

    def _loop_function(self):
        """The step loop written out for this run (:mod:`cosim.program`), with only what the
        run has: the real-time wait, the manipulators, the reads of recorded variables that
        are not outputs, the observers. A point that is the first, the last or touched from
        outside gets its program from the algorithm; the others run their phase's, written
        into the loop if there is only one."""
        scenario, algorithm = self.scenario, self.algorithm
        source = Source("advance", "execution, first, end, step_finished")

        def bind(value, prefix):
            return source.bind(value, prefix)

        def record():
            with source.block(f"if k == {scenario.steps} or not k % {scenario.decimation}:") \
                    if scenario.decimation > 1 else contextlib.nullcontext():
                for read in self.record_reads:
                    source.add(f"{bind(read, 'read')}(t)")
                values = bind(algorithm.values, "values")
                row = f"{values}[:{self._row_width}]" if self._row_slots is None \
                    else "[" + ", ".join(f"{values}[{s}]" for s in self._row_slots) + "]"
                source.add(f"row = {row}")
                for recorder in self.recording_observers:
                    source.add(f"{bind(recorder, 'record')}(row)")

        def check():  # the fail_if conditions, at every point
            values = bind(algorithm.values, "values")
            for condition in self.system.fail_if:
                holds = condition.expression(f"{values}[{algorithm.slot(condition.target)}]")
                source.add(f"if {holds}: {bind(self._fail, 'fail')}(t, {bind(condition, 'condition')})")

        def macro_step(point, step, active: str, may_be_last: bool = False):
            point()
            record()
            check()
            if may_be_last:
                source.add(f"if k == {scenario.steps}: k += 1; break")
            source.add("if step_finished is not None and not step_finished(t, execution): return False")
            step()
            for observer in self.stepping_observers:
                source.add(f"{bind(observer, 'observer')}.stepped(k, t + {scenario.step!r}, {active})")
            # the callback may have set variables (see set()): the next point is a touched one
            source.add(f"if {bind(self._touched, 'touched')}: k += 1; break")

        def calls(*lines):  # what writes these lines
            def write():
                for line in lines:
                    source.add(line)
            return write

        source.add("k = first")
        with source.block("try:"):
            with source.block("for k in range(first, end):"):
                source.add(f"if {bind(self.interrupted.is_set, 'interrupted')}(): raise {bind(Interrupted, 'Interrupted')}")
                source.add(f"t = {scenario.start!r} + k * {scenario.step!r}")
                if self.timer:
                    source.add(f"{bind(self.timer.wait, 'wait')}(k)")
                due = "".join(f" or t >= {bind(m, 'manipulator')}.due" for m in self.manipulators)
                source.add(f"touched = {bind(self._manipulated, 'manipulated')}(k, t) "
                           f"if {bind(self._touched, 'touched')}{due} else {bind(_NOTHING, 'nothing')}")
                program = f"point, step, active = {bind(algorithm.program, 'program')}(k, touched)"
                with source.block(f"if touched or not k or k == {scenario.steps}:"):
                    macro_step(calls(program, "point(t)"), calls("step(k, t)"), "active", may_be_last=True)
                    source.add("continue")
                programs = algorithm.programs_by_phase()
                if programs is not None and len(programs) == 1:  # written into the loop
                    macro_step(lambda: algorithm.write_point(source, 0), lambda: algorithm.write_step(source, 0),
                               bind(programs[0][2], "active"))
                else:
                    by_phase = program if programs is None else \
                        f"point, step, active = {bind(programs, 'programs')}[k % {len(programs)}]"
                    macro_step(calls(by_phase, "point(t)"), calls("step(k, t)"), "active")
            source.add("else: k = end")
        with source.block("finally:"):
            source.add("execution.step_index = k  # the next macro step (this one, if it failed)")
        source.add("return True")
        return source.compile()

    @staticmethod
    def _fail(t, condition):
        raise ConditionFailed(f"t={t:g} s: {condition.reason} (fail_if {condition.text})")

    def _manipulated(self, k, t) -> set:
        """Apply the manipulators at ``t``; the components touched since the last step."""
        touched = set(self._touched)
        self._touched.clear()
        active = self.algorithm.active(k)
        for manipulator in self.manipulators:
            hit = manipulator.apply(t, active)
            if hit:
                touched = touched | hit
        return touched

    def close(self):
        """Terminate and free every instance (motors stop: an FMU of hardware stops in terminate)."""
        for slave in self.slaves.values():
            slave.close()

    def latest(self, component: str, variable: str):
        """A connected or recorded output as read at the last communication point (after a
        Gauss-Seidel step: an output without feedthrough as the step left it)."""
        return self.algorithm.latest((component, variable))

    def value(self, component: str, variable: str):
        """The present value of a variable (between macro steps)."""
        return self.slaves[component].get(variable)

    def set(self, component: str, values: dict):
        """Set unconnected inputs or tunable parameters between macro steps (a caller driving
        the clock); the next communication point reads the component's outputs anew."""
        self.slaves[component].set(values)
        self._touched.add(component)

    # --- recording -----------------------------------------------------------------------------

    def _compile_record(self):
        """Outputs are read at every communication point already; other recorded variables
        (states, parameters) get a read of their own. The recorded variables hold the first
        slots of the algorithm's values, in order, unless one is recorded twice."""
        system, algorithm = self.system, self.algorithm
        others = {}
        for component, variable in system.record:
            if system.components[component].variables[variable].causality != "output":
                others.setdefault(component, []).append(variable)
        self.record_reads = [algorithm.record_function(c, vs) for c, vs in others.items()]
        slots = [TIME_SLOT] + [algorithm.slot(key) for key in self.record_keys]
        self._row_width = len(slots)
        self._row_slots = None if slots == list(range(len(slots))) else slots  # None: the first len(slots)
        self.recording_observers = [o.record for o in self.observers if hasattr(o, "record")]
        self.stepping_observers = [o for o in self.observers if hasattr(o, "stepped")]
