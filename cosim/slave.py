"""One co-simulation FMU (FMI 2.0: :class:`FmuSlave`, FMI 3.0: :class:`Fmu3Slave`; :func:`open_slave`
picks), driven through fmpy, with variables by name.

The call sequence, as in libcosim's slave: :meth:`FmuSlave.initialize` (start values,
setup, initialisation mode), then :meth:`set` / :meth:`step` / :meth:`get` as often as
needed, then :meth:`close`. :meth:`get_state` and :meth:`set_state` roll back.

An FMU may ask to end the simulation (FMI 2.0: fmi2Discard from doStep, then
fmi2Terminated true; FMI 3.0: doStep's terminateSimulation): the step then raises
:class:`FmuTerminated`, which is the run's end, not a failure (as in fmpy), unless the FMU
logged an error in that step. (pythonfmu's FMUs answer every refused step so, cppfmu
taking a step that returns False for a request to end; ours answer fmi2Error, see
fmus/front.c.)
"""

import itertools
import os
import shutil
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from ctypes import byref

from fmpy import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Discard, fmi2LastSuccessfulTime,
                       fmi2Terminated, fmi2True, fmi2ValueReference, fmi2Warning)
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

from .errors import FmuLog
from .fmi_types import types_of

#: FMI statuses worse than a warning, as fmpy names them.
_STATUS = {2: "discard", 3: "error", 4: "fatal", 5: "pending"}


_LOGS: dict = {}  # an FMI 2.0 instance's componentEnvironment -> its FmuLog
_ENVIRONMENTS = itertools.count(1)


@fmi2CallbackLoggerTYPE
def _dispatch(environment, instance, status, category, message):
    """The logger of every FMI 2.0 instance: the message to its instance's log (none once freed)."""
    log = _LOGS.get(environment)
    if log is not None:
        log(environment, instance, status, category, message)


def open_slave(path, instance_name: str | None = None, model=None, unzip_dir: Path | None = None):
    """The slave of the FMU at ``path``, for its FMI version (see :class:`FmuSlave`)."""
    model = model or read_model_description(path)
    kind = Fmu3Slave if model.fmiVersion.startswith("3") else FmuSlave
    return kind(path, instance_name, model, unzip_dir)


class FmuError(Exception):
    """An FMU call failed; the message names the FMU, the call, the time and the FMU's reason.

    The reason is looked up when the message is read: pythonfmu 0.7 may deliver an FMU's log
    messages only during a later call to another pythonfmu FMU of the process.
    """

    def __init__(self, text: str, log: FmuLog | None = None, since: int = 0, fallback: str = ""):
        super().__init__(text)
        self.text, self.log, self.since, self.fallback = text, log, since, fallback

    def __str__(self):
        if self.log is None:
            return self.text
        return f"{self.text}: {self.log.reason(since=self.since) or self.fallback}"


class FmuTerminated(Exception):
    """The FMU asked to end the simulation in its step from ``time`` (it reached
    ``reached``): the run ends at ``time``, its last communication point."""

    def __init__(self, component: str, time: float, reached: float | None):
        short = reached is not None and abs(reached - time) > 1e-9 * max(1.0, abs(time))
        at = f" (it reached t={reached:g} s)" if short else ""
        super().__init__(f"{component} asked to end the simulation in its step from t={time:g} s{at}")
        self.component, self.time, self.reached = component, time, reached


class FmuSlave:
    """An instance of an FMI 2.0 co-simulation FMU."""

    value_counts = False  # whether get/set calls take the number of values after the buffer (FMI 3.0)

    def __init__(self, path, instance_name: str | None = None, model=None, unzip_dir: Path | None = None):
        """``model`` (fmpy's ModelDescription) and ``unzip_dir`` (the FMU extracted there) spare
        reading and extracting the FMU again; a given folder is left for its owner to remove."""
        self.path = Path(path)
        self.model = model or read_model_description(self.path)
        if self.model.coSimulation is None:
            raise FmuError(f"{self.path.name} is not a co-simulation FMU")
        self.name = instance_name or self.model.modelName
        self.variables = {v.name: v for v in self.model.modelVariables}
        self.types = types_of(self.model.fmiVersion)
        self.log = FmuLog(self.name)
        self.time = 0.0  # where step() left it (the master's compiled calls pass their time instead)
        self.call_seconds = 0.0  # wall time in the FMU's timed calls (step's, the master's)
        self.last_step_seconds = 0.0  # wall time of the last timed doStep
        self.can_roll_back = bool(self.model.coSimulation.canGetAndSetFMUstate)
        self._owns_unzip_dir = unzip_dir is None
        self._unzip_dir = extract(self.path) if unzip_dir is None else str(unzip_dir)
        mark, folder = FmuLog.mark(), os.getcwd()
        try:
            self._fmu = self._instantiate()
        except Exception as error:  # noqa: BLE001 (fmpy's for a binary that is missing, does not load, or refuses)
            os.chdir(folder)  # fmpy leaves the process in the binary's folder when the binary does not load
            _LOGS.pop(getattr(self, "_environment", None), None)
            if self._owns_unzip_dir:
                shutil.rmtree(self._unzip_dir, ignore_errors=True)
            reason = self.log.reason(since=mark) or str(error).replace(str(self._unzip_dir), "")
            raise FmuError(f"{self.name}: {self.path.name} cannot be instantiated: {reason}") from None
        # The step loop calls the library's functions directly (fmpy's wrappers add two Python
        # calls to each); statuses worse than a warning raise FmuError as fmpy's would.
        self.handle, self.do_step = self._fmu.component, self._step_function()

    def _instantiate(self):
        """An FMU2Slave with our instance name and our logger (fmpy's helper names it after the model).

        fmpy's proxy, which formats an FMU's printf-style messages, keeps the one logger it was
        last given for the whole process: every instance gets the same one, :func:`_dispatch`,
        which never goes away and hands a message to its instance's log by the environment."""
        from fmpy.logging import addLoggerProxy
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _dispatch
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        callbacks.componentEnvironment = self._environment = next(_ENVIRONMENTS)
        _LOGS[self._environment] = self.log
        addLoggerProxy(byref(callbacks))
        self._callbacks = callbacks  # the FMU keeps pointers to them
        fmu = FMU2Slave(guid=self.model.guid, unzipDirectory=self._unzip_dir,
                        modelIdentifier=self.model.coSimulation.modelIdentifier, instanceName=self.name)
        fmu.instantiate(callbacks=callbacks, loggingOn=True)
        return fmu

    def _step_function(self):
        """``do_step(handle, t, h, no_set_prior) -> status``: fmi2DoStep itself."""
        return self._fmu.dll.fmi2DoStep

    def _initialize(self, start_time, stop_time):
        self._fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self._fmu.enterInitializationMode()
        self._fmu.exitInitializationMode()

    def asked_to_end(self) -> tuple[bool, float | None]:
        """After a doStep returned fmi2Discard: (whether the FMU asked to end the simulation, the
        time it reached). An FMU that cannot tell has not asked."""
        try:
            terminated = self._fmu.getBooleanStatus(fmi2Terminated)
        except FMICallException:
            terminated = False
        try:
            reached = self._fmu.getRealStatus(fmi2LastSuccessfulTime)
        except FMICallException:
            reached = None
        return bool(terminated), reached

    def initialize(self, start_time: float = 0.0, start_values: dict | None = None, stop_time: float | None = None):
        """Apply start values and run the FMU's initialisation, telling it the run's stop time
        (None: the run has none, it ends when it is stopped).

        An FMU that logs an error while initialising has failed, whatever status it returns.
        """
        self.time = start_time
        first_message = FmuLog.mark()
        self._call("setting start values", self.set, start_values or {})
        self._call("initialization", self._initialize, start_time, stop_time)
        error = self.log.reason(since=first_message, at_least=3)
        if error:
            raise FmuError(f"{self.name}: initialization failed: {error}")
        return self

    def set(self, values: dict):
        """Set variables by name."""
        for name, value in values.items():
            variable = self.variables[name]
            getattr(self._fmu, "set" + self.types[variable.type].accessor)([variable.valueReference], [value])

    def get(self, name: str):
        """The present value of one variable."""
        variable = self.variables[name]
        value = getattr(self._fmu, "get" + self.types[variable.type].accessor)([variable.valueReference])[0]
        return value.decode() if isinstance(value, bytes) else value  # fmpy gives an FMI 2.0 String as bytes

    def get_many(self, names) -> list:
        return [self.get(name) for name in names]

    def step(self, step_size: float, at: float | None = None):
        """Advance by one communication step, from ``at`` (default: where the last step ended)."""
        if at is not None:
            self.time = at
        mark, start = FmuLog.mark(), time.perf_counter()
        status = self.do_step(self.handle, self.time, step_size, fmi2True)
        self.last_step_seconds = time.perf_counter() - start
        self.call_seconds += self.last_step_seconds
        if status > fmi2Warning:
            self.failing("doStep", self.do_step.__name__)(self.time, mark, status)
        self.time += step_size

    def calls(self, names, direction: str) -> list:
        """The raw FMI calls that get (``direction`` "Get") or set ("Set") ``names``: one per
        type, as (function, value-reference array, value buffer, positions in ``names``).
        A call is ``function(handle, references, len(positions), buffer)`` (and the count again
        after the buffer if :attr:`value_counts`); the buffers are made here, once."""
        groups = {}
        for position, name in enumerate(names):
            variable = self.variables[name]
            groups.setdefault(variable.type, []).append((position, variable.valueReference))
        calls = []
        prefix = "fmi3" if self.value_counts else "fmi2"
        for kind, members in groups.items():
            accessor = self.types[kind].accessor
            references = (fmi2ValueReference * len(members))(*[r for _, r in members])
            calls.append((getattr(self._fmu.dll, f"{prefix}{direction}{accessor}"), references,
                          (self.types[kind].c_type * len(members))(), [p for p, _ in members]))
        return calls

    def failing(self, what: str, function: str):
        """A function raising the FmuError of ``what`` (made by the FMI ``function``) failing
        at t with ``status``, explained by the messages logged from ``mark`` on."""
        def fail(t, mark, status):
            self.time = t
            if what == "doStep" and status == fmi2Discard:
                asked, reached = self.asked_to_end()
                if asked and self.log.reason(since=mark, at_least=3) is None:  # one that logs an error failed
                    raise FmuTerminated(self.name, t, reached) from None
                if reached is not None:
                    self._raise(what, mark, f"it discarded the step and reached only t={reached:g} s; the master's "
                                            f"steps are fixed and cannot be shortened: use a smaller step")
            self._raise(what, mark, f"{function} returned status {status} ({_STATUS.get(status, 'illegal')})")
        return fail

    def writer(self, names):
        """A function ``write(values, t)`` setting ``names`` to ``values`` at time t (one FMI
        call per type)."""
        what = "setting " + ", ".join(names)
        calls = [(*call, self.failing(what, call[0].__name__)) for call in self.calls(names, "Set")]
        handle, counts = self.handle, self.value_counts

        def write(values, t):
            mark = FmuLog.mark()
            for function, references, buffer, positions, fail in calls:
                for slot, position in enumerate(positions):
                    value = values[position]
                    buffer[slot] = value.encode() if isinstance(value, str) else value  # a String's as UTF-8
                status = function(handle, references, len(positions), buffer, len(positions)) if counts \
                    else function(handle, references, len(positions), buffer)
                if status > fmi2Warning:
                    fail(t, mark, status)
        return write

    def get_state(self):
        """A snapshot of the FMU (and of its time) to come back to."""
        return self._fmu.getFMUstate(), self.time

    def set_state(self, snapshot):
        state, self.time = snapshot
        self._fmu.setFMUstate(state)

    def free_state(self, snapshot):
        self._fmu.freeFMUstate(snapshot[0])

    def close(self):
        """Terminate and free the instance; remove the extracted files."""
        if self._fmu is not None:
            try:
                self._fmu.terminate()
            except FMICallException:
                pass  # a failed FMU may refuse to terminate; it is freed all the same
            self._fmu.freeInstance()
            self._fmu = None
            _LOGS.pop(getattr(self, "_environment", None), None)
            if self._owns_unzip_dir:
                shutil.rmtree(self._unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, what, function, *args, **kwargs):
        """A call before the run's first step (``what`` it does)."""
        first_message = FmuLog.mark()
        try:
            return function(*args, **kwargs)
        except FMICallException as error:
            raise FmuError(f"{self.name}: {what} failed", self.log, first_message, str(error)) from None

    def _raise(self, what, since, fallback):
        raise FmuError(f"{self.name}: {what} failed at t={self.time:g} s", self.log, since, fallback) from None


class Fmu3Slave(FmuSlave):
    """An instance of an FMI 3.0 co-simulation FMU, without event mode or early return."""

    value_counts = True
    _ASKED_TO_END = fmi2Discard  # what do_step returns when the FMU set terminateSimulation

    def _instantiate(self):
        fmu = FMU3Slave(guid=self.model.guid, unzipDirectory=self._unzip_dir,
                        modelIdentifier=self.model.coSimulation.modelIdentifier, instanceName=self.name)
        log = self.log
        fmu.instantiate(loggingOn=True, logMessage=lambda environment, status, category, message:
                        log(environment, None, status, category, message))
        return fmu

    def _step_function(self):
        """fmi3DoStep with its out-arguments kept here: a step whose FMU asks to end the
        simulation returns fmi2Discard's 2 (then :meth:`asked_to_end` says so)."""
        call = self._fmu.dll.fmi3DoStep
        event, terminate, early, reached = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        out = byref(event), byref(terminate), byref(early), byref(reached)
        self._terminate, self._reached = terminate, reached

        def do_step(handle, t, h, no_set_prior):
            status = call(handle, t, h, no_set_prior, *out)
            return self._ASKED_TO_END if terminate.value and status <= fmi2Warning else status
        do_step.__name__ = "fmi3DoStep"  # as failure messages name it
        return do_step

    def _initialize(self, start_time, stop_time):
        self._fmu.enterInitializationMode(startTime=start_time, stopTime=stop_time)
        self._fmu.exitInitializationMode()

    def asked_to_end(self) -> tuple[bool, float | None]:
        return bool(self._terminate.value), self._reached.value if self._terminate.value else None

    def get_state(self):
        return self._fmu.getFMUState(), self.time

    def set_state(self, snapshot):
        state, self.time = snapshot
        self._fmu.setFMUState(state)

    def free_state(self, snapshot):
        self._fmu.freeFMUState(snapshot[0])
