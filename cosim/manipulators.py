"""Manipulators (libcosim's word): what changes the components' variables from outside the
connections, applied at the start of a macro step: scheduled events, and signals driving
unconnected inputs. ``due`` is the time from which a manipulator has something to apply
(the step loop calls it from then on only)."""

import collections
import math

_NOTHING = frozenset()  # what a manipulator touched when it changed no output
EVENT_SLACK = 1e-9  # an event applies at the first point from its time less this many steps


class Events:
    """The scenario's events: at their time, inputs and tunable parameters get new values."""

    def __init__(self, events: list, slaves: dict, step_size: float):
        self.pending = collections.deque(events)  # (time, {(component, variable): value}), by time
        self.slaves, self.slack = slaves, EVENT_SLACK * step_size
        self.due = self._next_due()

    def __bool__(self):
        return bool(self.pending)

    def apply(self, t: float, active: set) -> set:
        """Apply the events due at ``t``; returns the components they touched."""
        if not self.pending or self.pending[0][0] > t + self.slack:  # most steps: none due
            return _NOTHING
        touched = set()
        while self.pending and self.pending[0][0] <= t + self.slack:
            _, values = self.pending.popleft()
            for (component, variable), value in values.items():
                self.slaves[component].set({variable: value})
                touched.add(component)
        self.due = self._next_due()
        return touched

    def _next_due(self) -> float:
        return self.pending[0][0] - self.slack if self.pending else math.inf


class Signals:
    """Signals (functions of time) written into the inputs they drive, one FMI call a component."""

    due = -math.inf  # every step

    def __init__(self, signals: list, slaves: dict):
        grouped = {}
        for (component, variable), signal in signals:
            grouped.setdefault(component, []).append((variable, signal))
        self.writers = [(c, slaves[c].writer([v for v, _ in items]), [s for _, s in items])
                        for c, items in grouped.items()]

    def __bool__(self):
        return bool(self.writers)

    def apply(self, t: float, active: set) -> set:
        for component, write, signals in self.writers:
            if component in active:
                write([signal(t) for signal in signals], t)
        return _NOTHING  # inputs only: outputs without feedthrough stay as they were
