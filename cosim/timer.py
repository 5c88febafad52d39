"""Real-time pacing: a run with hardware in it keeps each macro step to the wall clock."""

import math
import time

from .errors import ConditionFailed, UserError


class DeadlineError(UserError):
    """A real-time run with overrun ``abort`` started a macro step late."""


class RealTimeTimer:
    """Waits for macro step k's moment on the wall clock. A step that starts more than half a
    step late is a missed deadline; the overrun policy then goes on (``warn``: late steps
    follow back to back until the loop catches up), gives up the missed slots (``skip``: the
    schedule moves on, so simulated time falls behind the wall clock by the skipped slots)
    or stops (``abort``)."""

    def __init__(self, step_size: float, start_time: float, overrun: str = "warn"):
        self.step_size, self.start_time, self.overrun = step_size, start_time, overrun
        self.missed_deadlines = 0
        self.skipped_slots = 0
        self.waited = 0.0  # s spent waiting for a step's moment
        self.wall_start = None  # wall time of step 0 in the (possibly moved) schedule

    def wait(self, k: int):
        now = time.perf_counter()
        if self.wall_start is None:
            self.wall_start = now
        step = self.step_size
        lateness = now - (self.wall_start + k * step)
        if lateness > 0.5 * step and k > 0:
            self.missed_deadlines += 1
            if self.overrun == "abort":
                raise DeadlineError(f"macro step {k} (t={self.start_time + k * step:g} s) started "
                                    f"{1000 * lateness:.1f} ms late: the loop cannot keep up with the "
                                    f"wall clock; use a longer step")
            if self.overrun == "skip":
                slots = math.ceil(lateness / step)
                self.skipped_slots += slots
                self.wall_start += slots * step
                lateness -= slots * step
        if lateness < 0:
            self.waited -= lateness
            time.sleep(-lateness)

    def check(self, steps: int, limit: float):
        """Fail the run if more than ``limit`` (a share) of its ``steps`` missed their deadline."""
        if self.missed_deadlines > limit * steps:
            raise ConditionFailed(f"{self.missed_deadlines} of {steps} macro steps missed their deadline, more "
                                  f"than the {100 * limit:g} % experiment.max_missed_deadlines allows")

    def figures(self) -> dict:
        return {"missed_deadlines": self.missed_deadlines, "skipped_slots": self.skipped_slots,
                "waited_s": self.waited}
