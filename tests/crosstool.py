"""Running our FMUs and SSP packages in other tools, for cross-checks against our master:
ecos's command-line program (:func:`ecos_program`, :func:`ecos_csv`), fmpy's SSP simulator
(:func:`fmpy_parameter_set`), and libcosim (the Open Simulation Platform's co-simulation
library) through the PyPI package ``libcosimpy`` (:func:`run_in_libcosim`).

libcosim loads the ``.ssp`` itself, as its SSP loader does for any package: the FMUs in
process (no proxyfmu), each component's first parameter set applied at the start (libcosimpy
asks for libcosim's default set, which is made of each component's first set; ours have one,
``initial``), and it steps all components with its fixed-step algorithm (Jacobi). Its
time-series observer labels a sample with the communication point it holds, the same as our
master: the row at ``t`` holds the values at ``t`` (the start's, after initialization, first).
"""

import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

NANOSECONDS = 1_000_000_000


def ecos_program(folder) -> str:
    """ecospy's C++ command-line program ``ecos`` (installed without its execute bit), copied
    into ``folder`` runnable: a host with no Python in it."""
    import shutil
    import ecospy
    program = Path(folder) / "ecos"
    if not program.exists():
        shutil.copy(Path(ecospy.__file__).parent / "binaries" / "ecos", program)
        program.chmod(0o755)
    return str(program)


def ecos_csv(path) -> dict:
    """ecos's CSV: columns 'component::variable[TYPE]', by 'component::variable'."""
    with open(path) as handle:
        header = [name.strip() for name in handle.readline().split(",")]
        rows = np.array([[float(v) for v in line.split(",")] for line in handle if line.strip()])
    return {name.split("[")[0]: rows[:, i] for i, name in enumerate(header)}


def fmpy_parameter_set(package: Path):
    """The package's own parameter sets as one for fmpy's ``simulate_ssp``, which ignores the
    SSD's parameter bindings: named from the system, Boolean literals as Booleans (fmpy 0.3
    sets a Boolean to ``value != 0.0``, which is true for the string 'false')."""
    import zipfile
    from fmpy.ssp.ssd import read_ssv
    merged = None
    with zipfile.ZipFile(package) as archive:
        sets = [name for name in archive.namelist() if name.startswith("resources/") and name.endswith(".ssv")]
    for resource in sets:
        parameters = read_ssv(str(package), resource=resource)
        for parameter in parameters.parameters:
            parameter.name = f"{Path(resource).stem}.{parameter.name}"
            if parameter.type == "Boolean":
                parameter.value = parameter.value == "true"
        if merged is None:
            merged = parameters
        else:
            merged.parameters += parameters.parameters
    return merged


def run_in_libcosim(package: Path, stop: float, step: float, outputs: list[tuple[str, str]]) -> dict:
    """Run the SSP ``package`` in libcosim from its start to ``stop`` in steps of ``step``
    seconds (a whole number of steps): {(component, variable): its values at every
    communication point, "time": the points' times}. Real and Integer outputs only (all that
    libcosim's time-series observer records). Raises RuntimeError with libcosim's own words
    when it refuses the package, a parameter of a parameter set, or a step."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    step_ns = round(step * NANOSECONDS)
    steps = round(stop / step)
    log_output_level(CosimLogLevel.WARNING)
    with _stdout_captured() as log:  # libcosim logs to the process's standard output
        try:
            execution = CosimExecution.from_ssp_file(str(package), step_size=step_ns)
        except AssertionError:  # libcosimpy's words hide libcosim's
            raise RuntimeError(f"libcosim cannot load {package}: {get_last_error_message()}") from None
    # libcosim skips a parameter it will not set, with a warning: a skipped one is a refusal
    messages = list(dict.fromkeys(re.sub(r"^(\[[^]]*\] *){3}", "", line) for line in log()))  # no stamps
    refused = [message for message in messages if message.startswith("SSP parameter set")]
    if refused:
        raise RuntimeError(f"libcosim refused parameters of {package}: " + "; ".join(refused))
    for message in messages:  # its other warnings (an Enumeration variable it ignores)
        print(f"libcosim: {message}", file=sys.stderr)

    observer = CosimObserver.create_time_series(buffer_size=steps + 1)  # unbuffered keeps the last 10000
    if not execution.add_observer(observer):
        raise RuntimeError(f"libcosim: {get_last_error_message()}")
    observed = []
    for component, variable in outputs:
        index = execution.slave_index_from_instance_name(component)
        if index is None:
            raise RuntimeError(f"libcosim has no component {component} in {package}")
        found = [v for v in execution.slave_variables(index) if v.name.decode() == variable]
        if not found:
            raise RuntimeError(f"libcosim has no variable {component}.{variable} in {package}")
        kind = CosimVariableType(found[0].type)
        if kind not in (CosimVariableType.REAL, CosimVariableType.INTEGER):
            raise ValueError(f"{component}.{variable} is {kind.name}: libcosim records only Real and Integer")
        observer.start_time_series(index, found[0].reference, kind)
        observed.append(((component, variable), index, found[0].reference, kind))

    if not execution.simulate_until(steps * step_ns):
        raise RuntimeError(f"libcosim failed at t = {execution.status().current_time / NANOSECONDS} s "
                           f"in {package}: {get_last_error_message()}")

    result = {"time": np.arange(steps + 1) * step_ns / NANOSECONDS}  # replaced by libcosim's own below
    for key, index, reference, kind in observed:
        read = (observer.time_series_real_samples if kind is CosimVariableType.REAL
                else observer.time_series_integer_samples)
        # libcosimpy trims a read by the count of step numbers 0 it returns, so the start's
        # sample (step 0) is read on its own, the rest from step 1
        start_times, start_numbers, start_values = read(index, reference, from_step=0, sample_count=2)
        times, numbers, values = read(index, reference, from_step=1, sample_count=steps)
        numbers = start_numbers[:1] + list(numbers)
        if numbers != list(range(steps + 1)):
            raise RuntimeError(f"libcosim recorded {len(numbers)} of the {steps + 1} points of {key}")
        result[key] = np.array(start_values[:1] + list(values))
        result["time"] = np.array(start_times[:1] + list(times)) / NANOSECONDS
    return result


class _stdout_captured:
    """What the process writes to file descriptor 1 inside the block (C libraries' output
    too): the context's value is a function returning the lines written."""

    def __enter__(self):
        self._file = tempfile.TemporaryFile(mode="w+")
        sys.stdout.flush()
        self._saved = os.dup(1)
        os.dup2(self._file.fileno(), 1)
        return lambda: self._lines

    def __exit__(self, *exception):
        sys.stdout.flush()
        os.dup2(self._saved, 1)
        os.close(self._saved)
        self._file.seek(0)
        self._lines = self._file.read().splitlines()
        self._file.close()
        return False
