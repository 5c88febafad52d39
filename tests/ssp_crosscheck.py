"""Every shipped scenario as an SSP package, run as shipped in other tools (ecos's command-line
program, libcosim through libcosimpy, fmpy's simulate_ssp) against our master's Jacobi run of
the same package: the largest difference in the lean angle (or, without one, the first
recorded Real output).

``python tests/ssp_crosscheck.py [SECONDS]`` prints the README's table (each scenario to its
stop, or to SECONDS); ``tests/test_ssp_crosscheck.py`` checks shorter runs against bounds.
"""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import cosim  # noqa: E402
from cosim.scenario import load_scenario  # noqa: E402
from cosim.ssp import export_ssp  # noqa: E402
from crosstool import ecos_csv, ecos_program, fmpy_parameter_set  # noqa: E402
from fmus.build import build_scenario_source  # noqa: E402

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
HARDWARE = ("hil_balance", "hil_balance_bluetooth")  # need the robot (or its twin) on a socket
TOOLS = ("ecos", "libcosim", "fmpy")


def compared_variable(scenario) -> str:
    """What the table compares: the lean angle (an output ``phi_B``) if the scenario records it,
    else its first recorded Real output."""
    from cosim.fmi_types import kind_of
    from cosim.system import build_system
    system = build_system(scenario)
    recorded = [(c, v) for c, v in system.record if kind_of(system.components[c].variables[v]) == "Real"
                and system.components[c].variables[v].causality == "output"]
    lean = [key for key in recorded if key[1] == "phi_B"]
    return ".".join((lean or recorded)[0])


def package_of(name: str, folder: Path) -> Path:
    """The shipped scenario ``name`` as an SSP package, as ``singletrack export-ssp`` writes it."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # what SSP cannot say: the table's notes
        return export_ssp(SCENARIOS / f"{name}.yaml", folder / f"{name}.ssp", inputs_builder=build_scenario_source)


def run_in_ecos(package: Path, stop: float, step: float, folder: Path) -> dict:
    """ecos's command-line program (no Python in its process) on the package, parameter set
    ``initial``: {"time": ..., "component.variable": ...} at the points it steps from."""
    environment = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    result = subprocess.run([ecos_program(folder), "simulate", "--path", str(package), "--stopTime", repr(stop),
                             "--stepSize", repr(step), "--parameterSet", "initial"], cwd=folder,
                            capture_output=True, text=True, timeout=1800, env=environment)
    if result.returncode != 0:
        raise RuntimeError(f"ecos failed on {package.name}: {(result.stdout + result.stderr)[-400:]}")
    return {name.replace("::", "."): values for name, values in ecos_csv(folder / f"{package.stem}.csv").items()}


def run_in_fmpy(package: Path, stop: float, step: float) -> dict:
    """fmpy's simulate_ssp on the package, handed the package's own parameter sets
    (:func:`crosstool.fmpy_parameter_set`). It labels a step's row with the step's start
    time: the rows are relabelled with the time they hold."""
    from fmpy.ssp.simulation import simulate_ssp
    result = simulate_ssp(str(package), stop_time=stop, step_size=step, parameter_set=fmpy_parameter_set(package))
    data = {name: np.asarray(result[name]) for name in result.dtype.names}
    data["time"] = data["time"] + step
    return data


def difference(ours, theirs, variable: str) -> float:
    """max |theirs - ours| of ``variable`` at the times both have."""
    mine = {round(t, 9): v for t, v in zip(ours["time"], ours[variable])}
    shared = [(mine[round(t, 9)], v) for t, v in zip(theirs["time"], theirs[variable]) if round(t, 9) in mine]
    return max(abs(a - b) for a, b in shared)


def crosscheck(name: str, folder: Path, seconds: float | None = None, tools=TOOLS) -> dict:
    """One shipped scenario: its package, our Jacobi run of it, each tool's max |difference| in
    the compared variable (:func:`compared_variable`), and the seconds each took."""
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    package = package_of(name, folder)
    stop = min(scenario.stop, seconds) if seconds else scenario.stop
    compared = compared_variable(scenario)
    ours = cosim.run(package, algorithm="jacobi", stop_time=stop, progress=False, plots=False).data
    row = {"scenario": name, "stop": stop, "compared": compared, "range": float(np.ptp(ours[compared]))}
    for tool in tools:
        started = time.perf_counter()
        try:
            theirs = _run_in(tool, package, stop, scenario.step, folder, compared)
            row[tool] = difference(ours, theirs, compared)
        except Exception as error:  # noqa: BLE001 (each tool fails its own way: the table says how)
            row[tool], row[f"{tool}_error"] = None, str(error).strip().splitlines()[-1][:160]
        row[f"{tool}_seconds"] = time.perf_counter() - started
    return row


def _run_in(tool, package, stop, step, folder, compared) -> dict:
    """One tool's run, in a process of its own (ecos's program is one; libcosim and fmpy load
    the FMUs into Python: a crash there, or an FMU left behind by a failed run, stays there)."""
    if tool == "ecos":
        return run_in_ecos(package, stop, step, folder)
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
    try:
        result = pool.submit(_run_here, tool, package, stop, step, compared).result()
    except BrokenProcessPool:
        raise RuntimeError(f"{tool} crashed the process") from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    if "error" in result:
        raise RuntimeError(result["error"])
    return result


def _run_here(tool, package, stop, step, compared) -> dict:
    """The tool's run, or {"error": what it said} (returned before the process may crash)."""
    try:
        if tool == "fmpy":
            return run_in_fmpy(package, stop, step)
        from crosstool import run_in_libcosim
        theirs = run_in_libcosim(package, stop, step, [tuple(compared.split("."))])
    except Exception as error:  # noqa: BLE001
        return {"error": str(error)}
    return {"time": theirs["time"], **{".".join(k): v for k, v in theirs.items() if k != "time"}}


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else None
    names = sorted(p.stem for p in SCENARIOS.glob("*.yaml") if p.stem not in HARDWARE)
    print("| scenario | simulated [s] | compared | its range | " + " | ".join(f"{t}: max abs diff" for t in TOOLS)
          + " |")
    print("| --- " * (4 + len(TOOLS)) + "|")
    with tempfile.TemporaryDirectory() as folder:
        for name in names:
            row = crosscheck(name, Path(folder), seconds)
            cells = [f"{row[t]:.2e}" if row[t] is not None else f"fails: {row[t + '_error']}" for t in TOOLS]
            print(f"| {name} | {row['stop']:g} | {row['compared']} | {row['range']:.3g} | " + " | ".join(cells)
                  + " |", flush=True)


if __name__ == "__main__":
    main()
