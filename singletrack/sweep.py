"""Parameter sweeps: one scenario run for every point of a grid or of a Monte-Carlo sample,
a figure taken from each run.

A point sets start values (``component.variable``); a figure is ``KIND:component.variable``
with KIND one of peak (max |x|), max, min, final, rms. Results go to ``sweep.csv`` as they
arrive, so a sweep that stops keeps what finished, and a re-run skips the points already there.

The runs are shared by this process and a pool of helper processes, one per further core;
each prepares the scenario once (its FMUs extracted once) and runs its points from it,
keeping every run in memory: only the figure comes back. ``serial`` runs them all in this
process; a ``scheduler`` address sends them to a Dask cluster instead.
"""

import collections
import contextlib
import csv
import importlib
import itertools
import math
from concurrent.futures import FIRST_COMPLETED, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from cosim.errors import UserError
from cosim.observers import Progress
from cosim.result_folder import make_folder

from .parallel import cores, helper_pool

FIGURES = {"peak": lambda x: float(np.max(np.abs(x))), "max": lambda x: float(np.max(x)),
           "min": lambda x: float(np.min(x)), "final": lambda x: float(x[-1]),
           "rms": lambda x: float(np.sqrt(np.mean(np.square(x))))}
OUTCOME = ["of", "figure", "status", "error"]  # sweep.csv's columns after the point's: a row of figure_of


def grid_points(specs: list[str]) -> list[dict]:
    """``comp.var=v1,v2,...`` for each axis: the cartesian product."""
    axes = []
    for spec in specs:
        name, sep, values = spec.partition("=")
        if not sep or "." not in name:
            raise UserError(f"--grid {spec}: write COMPONENT.VARIABLE=V1,V2,..., e.g. body.l_2=0,0.05,0.1")
        try:
            numbers = [float(v) for v in values.split(",") if v.strip()]
        except ValueError:
            raise UserError(f"--grid {spec}: the values must be numbers") from None
        if not numbers:
            raise UserError(f"--grid {spec}: the grid is empty; give at least one value")
        axes.append([(name.strip(), v) for v in numbers])
    if not axes:
        raise UserError("the sweep is empty: give --grid COMPONENT.VARIABLE=V1,V2,... or --samples with --vary")
    return [dict(combination) for combination in itertools.product(*axes)]


def sample_points(count: int, specs: list[str], seed: int) -> list[dict]:
    """``count`` draws; each spec ``comp.var=normal:mean,std`` or ``comp.var=uniform:low,high``."""
    if count < 1:
        raise UserError(f"--samples {count}: give at least one sample")
    if not specs:
        raise UserError("--samples needs --vary COMPONENT.VARIABLE=normal:MEAN,STD (or uniform:LOW,HIGH)")
    rng = np.random.default_rng(seed)
    draws = {}
    for spec in specs:
        name, _, law = spec.partition("=")
        kind, _, arguments = law.partition(":")
        try:
            a, b = (float(v) for v in arguments.split(","))
        except ValueError:
            raise UserError(f"--vary {spec}: write normal:MEAN,STD or uniform:LOW,HIGH") from None
        if kind == "normal":
            draws[name.strip()] = rng.normal(a, b, count)
        elif kind == "uniform":
            draws[name.strip()] = rng.uniform(a, b, count)
        else:
            raise UserError(f"--vary {spec}: the distribution must be normal or uniform")
    return [{name: float(values[i]) for name, values in draws.items()} for i in range(count)]


def parse_figure(text: str):
    kind, _, variable = text.partition(":")
    if kind not in FIGURES or "." not in variable:
        raise UserError(f"--figure {text}: write KIND:COMPONENT.VARIABLE with KIND one of {', '.join(FIGURES)}")
    return kind, variable


def figure_of(prepared, point: dict, figure: tuple) -> dict:
    """One run of a prepared scenario at ``point``, in memory: the point, its figure, and
    whether it succeeded."""
    from cosim import RunError
    kind, variable = figure
    row = {**point, "of": ":".join(figure)}
    try:
        results = prepared.run(set_values=point, progress=False, plots=False)
        return {**row, "figure": FIGURES[kind](results[variable]), "status": "ok", "error": ""}
    except RunError as error:
        if error.interrupted:  # Ctrl-C or SIGTERM: the sweep stops, not just this point
            raise
        return {**row, "figure": math.nan, "status": "failed", "error": str(error)}
    except Exception as error:  # noqa: BLE001 (a failed run is reported, the sweep goes on)
        return {**row, "figure": math.nan, "status": "failed", "error": str(error)}


def run_point(scenario: str, point: dict, figure: tuple) -> dict:
    """One run on a Dask worker (which keeps nothing between tasks)."""
    from cosim import prepare
    with prepare(scenario) as prepared:
        return figure_of(prepared, point, figure)


def run_sweep(scenario, points: list[dict], figure: tuple, out_dir: Path, scheduler: str | None = None,
              serial: bool = False, progress: bool | None = None, plot: Path | None = None,
              monte_carlo: bool = False) -> list[dict]:
    """Run every point not yet in ``out_dir/sweep.csv``; returns all rows (earlier ones too).
    With ``plot``, :func:`plot_sweep` draws them there: in a helper process if there is one
    (it imported matplotlib while this process ran points)."""
    from cosim import prepare
    from cosim.system import start_values_with
    scenario = Path(scenario)
    table, names = out_dir / "sweep.csv", list(points[0])
    done = _read_done(table, names, ":".join(figure))
    todo = [p for p in points if _key(p, names) not in done]
    helpers = 0 if serial or scheduler else min(len(todo) - 1, cores() - 1)
    with _helpers(helpers, scenario) as pool:  # they prepare while this process does
        with prepare(scenario) as prepared:  # a bad scenario or point fails here, in one line
            start_values_with(prepared.system, {tuple(k.split(".", 1)): v for k, v in points[0].items()})
            units = _units(prepared.system, names + [figure[1]])
            make_folder(out_dir)
            rows = list(done.values())
            new_file = not table.exists()
            with table.open("a", newline="") as handle:
                writer = csv.DictWriter(handle, fieldnames=names + OUTCOME)
                if new_file:
                    writer.writeheader()
                bar = Progress(len(todo), progress, unit="runs")
                for index, row in enumerate(_execute(prepared, str(scenario), todo, figure, scheduler,
                                                     pool, helpers)):
                    writer.writerow(row)
                    handle.flush()
                    rows.append(row)
                    bar.update(index + 1)
                bar.close()
        if plot is not None:
            arguments = (rows, names, figure, plot, monte_carlo, units)
            if pool is None:
                plot_sweep(*arguments)
            else:
                pool.submit(plot_sweep, *arguments).result()
        return rows


@contextlib.contextmanager
def _helpers(count: int, scenario: Path):
    """A pool of ``count`` helper processes, started at once (None for none)."""
    if count < 1:
        yield None
        return
    pool = helper_pool(count, _prepare_worker, str(scenario))
    try:
        yield pool
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def plot_sweep(rows: list[dict], names: list, figure: tuple, path: Path, monte_carlo: bool, units: dict):
    """Write a PNG of :func:`sweep_figure`."""
    from cosim.plotting import save
    save(sweep_figure(rows, names, figure, monte_carlo, units), path)


def sweep_figure(rows: list[dict], names: list, figure: tuple, monte_carlo: bool, units: dict):
    """The figure against the first swept variable (a grid) or its histogram (Monte-Carlo);
    ``units`` of the swept variables and the figure's."""
    from cosim.plotting import axis_label, style_axis
    import matplotlib.pyplot as plt
    values = [float(r["figure"]) for r in rows if r["status"] == "ok"]
    fig, axis = plt.subplots(figsize=(7, 4), layout="constrained")
    label = axis_label(f"{figure[0]} of {figure[1]}", units.get(figure[1]))
    if monte_carlo:
        axis.hist(values, bins=max(5, int(math.sqrt(len(values)))))
        axis.set_xlabel(label)
        axis.set_ylabel("runs")
        style_axis(axis, "y", "Integer")
        style_axis(axis, "x")
    else:
        ok = sorted((float(r[names[0]]), float(r["figure"])) for r in rows if r["status"] == "ok")
        axis.plot([x for x, _ in ok], [y for _, y in ok], "o-")
        axis.set_xlabel(axis_label(names[0], units.get(names[0])))
        axis.set_ylabel(label)
        style_axis(axis, "x")
        style_axis(axis, "y")
    axis.grid(True, alpha=0.3)
    return fig


def _units(system, names: list) -> dict:
    """The unit of each of ``names`` (component.variable) that the system has."""
    found = {}
    for name in names:
        component, _, variable = name.partition(".")
        if component in system.components and variable in system.components[component].variables:
            found[name] = system.unit(component, variable)
    return found


def _execute(prepared, scenario, points, figure, scheduler, pool, helpers):
    """Yield finished rows: from the Dask cluster at ``scheduler``, or from this process
    (``prepared``) and the ``helpers`` processes of ``pool`` (if any) on the other cores."""
    if scheduler:
        yield from _on_dask(scenario, points, figure, scheduler)
        return
    if pool is None:
        for point in points:
            yield figure_of(prepared, point, figure)
        return
    queue, running = collections.deque(points), set()
    try:  # on Ctrl-C this process stops; the helpers, which ignore it, end with their point
        while queue or running:
            while queue and len(running) < 2 * helpers:  # one running and one waiting per helper
                running.add(pool.submit(_run_in_worker, queue.popleft(), figure))
            if queue:  # this process takes its share meanwhile
                yield figure_of(prepared, queue.popleft(), figure)
            finished = [f for f in running if f.done()] if queue else \
                wait(running, return_when=FIRST_COMPLETED).done
            for future in finished:
                running.discard(future)
                yield future.result()
    except BrokenProcessPool:
        raise UserError("a helper process of the sweep failed or died (it could not prepare the scenario, "
                        "ran out of memory, or an FMU crashed it); the points done are in sweep.csv, and "
                        "a re-run with --serial does the rest") from None


_WORKER_SCENARIO = None  # in a pool's worker: the scenario prepared once


def _prepare_worker(scenario):
    from cosim import prepare
    global _WORKER_SCENARIO
    _WORKER_SCENARIO = prepare(scenario)
    importlib.import_module("cosim.plotting")  # matplotlib ready to draw the sweep's figure at the end
    return _WORKER_SCENARIO


def _run_in_worker(point, figure):
    return figure_of(_WORKER_SCENARIO, point, figure)


def _on_dask(scenario, points, figure, scheduler):
    from distributed import Client, as_completed as completed
    try:
        client = Client(scheduler, timeout="5s")
    except (OSError, TimeoutError) as error:
        raise UserError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({error}); check the "
                        f"address (e.g. tcp://host:8786) or leave it out to use this machine's cores") from None
    try:
        futures = [client.submit(run_point, scenario, point, figure, pure=False) for point in points]
        for future in completed(futures):
            yield future.result()
    finally:
        client.close()


def _key(point, names):
    return tuple(round(float(point[n]), 12) for n in names)


def _read_done(table: Path, names: list, label: str) -> dict:
    """The points of ``table`` done for the figure ``label``, by their values (a table of
    another sweep, other columns, is refused)."""
    if not table.exists():
        return {}
    done = {}
    with table.open(newline="") as handle:
        reader = csv.DictReader(handle)
        if reader.fieldnames and reader.fieldnames != names + OUTCOME:
            raise UserError(f"{table} holds another sweep (columns {', '.join(reader.fieldnames)}); "
                            f"give another folder with -o or remove it")
        for row in reader:
            if row["status"] == "ok" and row["of"] == label:
                done[_key(row, names)] = row
    return done
