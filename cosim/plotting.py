"""Figures of simulated and measured signals: a panel per signal against time (or another
signal), lines compared in a panel, and trajectories in the plane.

Every axis names its unit (``[1]`` for a dimensionless one, ``(no unit)`` where the FMU
declares none); Integer axes tick at whole numbers and Boolean ones at false and true, drawn
as steps; tick labels never use an offset (``+1.615e1``); legends stand beside the axes,
outside the data; long y-labels wrap so that they stay within their panel.
"""

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)
from matplotlib.ticker import FixedFormatter, FixedLocator, MaxNLocator  # noqa: E402

PANEL_HEIGHT = 1.5  # inches a panel
WIDTH = 9.0  # inches, room for a legend beside the axes
LABEL_SIZE = 8  # points
DPI = 110
DISCRETE = ("Integer", "Enumeration", "Boolean")  # the kinds drawn as steps, ticked at whole numbers


def axis_label(name: str, unit: str | None, kind: str = "Real") -> str:
    """``name [unit]``: ``[1]`` for a dimensionless unit, ``(Boolean)`` for a Boolean, ``(no
    unit)`` where none is declared."""
    if kind == "Boolean":
        return f"{name} (Boolean)"
    return f"{name} [{unit}]" if unit else f"{name} (no unit)"


def kind_of_values(values) -> str:
    """The kind a column's numpy type tells: Boolean, Integer or Real."""
    dtype = np.asarray(values).dtype
    return "Boolean" if dtype == np.bool_ else "Integer" if dtype.kind in "iu" else "Real"


def style_axis(axis, which: str = "y", kind: str = "Real"):
    """Ticks for values of ``kind`` on an axis ("x" or "y"), without an offset."""
    ticks = axis.yaxis if which == "y" else axis.xaxis
    if kind == "Boolean":
        ticks.set_major_locator(FixedLocator([0, 1]))
        ticks.set_major_formatter(FixedFormatter(["false", "true"]))
        (axis.set_ylim if which == "y" else axis.set_xlim)(-0.15, 1.15)
        return
    if kind in DISCRETE:
        ticks.set_major_locator(MaxNLocator(integer=True))
    axis.ticklabel_format(axis=which, useOffset=False)


def plot_signals(time, signals: dict, units: dict, path: Path, **options):
    """Write a PNG of :func:`signals_figure`."""
    save(signals_figure(time, signals, units, **options), path)


def signals_figure(time, signals: dict, units: dict, title: str = "", x_label: str = "time [s]",
                   kinds: dict | None = None, x_kind: str = "Real"):
    """A panel per signal against ``time`` (or another signal: ``x_label`` and ``x_kind``);
    ``kinds`` maps a signal to its FMI kind (default: its values' type)."""
    kinds = kinds or {}
    fig, axes = _panels(len(signals))
    for axis, (name, values) in zip(axes, signals.items()):
        kind = kinds.get(name) or kind_of_values(values)
        axis.plot(time, np.asarray(values, dtype=float), linewidth=1.0,
                  drawstyle="steps-post" if kind in DISCRETE else "default")
        _label(axis, axis_label(name, units.get(name), kind))
        style_axis(axis, "y", kind)
        style_axis(axis, "x", x_kind)
        axis.grid(True, alpha=0.3)
    return _finished(fig, axes, x_label, title)


def plot_comparison(time, panels: dict, units: dict, path: Path, title: str = ""):
    """Write a PNG of :func:`comparison_figure`."""
    save(comparison_figure(time, panels, units, title), path)


def comparison_figure(time, panels: dict, units: dict, title: str = ""):
    """One panel per entry of ``panels`` ({panel: {label: values}}), the lines of a panel
    overlaid, the legend beside it: the first line (the measured one, say) wide and grey
    beneath the others, so that it shows where they cover it."""
    fig, axes = _panels(len(panels))
    for axis, (name, lines) in zip(axes, panels.items()):
        for index, (label, values) in enumerate(lines.items()):
            style = {"linewidth": 2.6, "color": "0.6", "zorder": 1} if index == 0 else \
                {"linewidth": 1.0, "color": f"C{index - 1}", "zorder": 2}
            axis.plot(time, values, label=label, **style)
        _label(axis, axis_label(name, units.get(name)))
        style_axis(axis, "y")
        style_axis(axis, "x")
        axis.grid(True, alpha=0.3)
        legend_beside(axis)
    return _finished(fig, axes, "time [s]", title)


def plot_trajectory(x, y, x_label: str, y_label: str, path: Path, **options):
    """Write a PNG of :func:`trajectory_figure`."""
    save(trajectory_figure(x, y, x_label, y_label, **options), path)


def trajectory_figure(x, y, x_label: str, y_label: str, title: str = "", reference=None):
    """The path (x, y) in the plane, equal aspect: its start and end marked, ticks along it
    showing the heading (the direction of travel), and ``reference`` (a :class:`Circle`, the
    commanded path) beneath it."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    fig, axis = plt.subplots(figsize=(7.5, 6.0), layout="constrained")
    if reference is not None:
        reference.draw(axis)
    axis.plot(x, y, linewidth=1.2, color="C0", label="path")
    where, dx, dy = heading_ticks(x, y)
    if len(where):
        length = 0.05 * max(np.ptp(x), np.ptp(y))
        axis.quiver(x[where], y[where], dx * length, dy * length, angles="xy", scale_units="xy", scale=1.0,
                    color="C0", width=0.005, pivot="mid", label="heading")
    axis.plot(x[:1], y[:1], "o", color="C2", markersize=8, label=f"start ({x[0]:.2f}, {y[0]:.2f})")
    axis.plot(x[-1:], y[-1:], "s", color="C3", markersize=8, label=f"end ({x[-1]:.2f}, {y[-1]:.2f})")
    axis.set_aspect("equal", adjustable="datalim")
    axis.set_xlabel(x_label)
    axis.set_ylabel(y_label)
    style_axis(axis, "x")
    style_axis(axis, "y")
    axis.grid(True, alpha=0.3)
    legend_beside(axis)
    if title:
        fig.suptitle(title)
    return fig


class Circle:
    """A circular reference path: centre (x, y) and radius, in the trajectory's unit."""

    def __init__(self, center, radius: float):
        self.center, self.radius = (float(center[0]), float(center[1])), float(radius)

    def draw(self, axis):
        angle = np.linspace(0.0, 2.0 * np.pi, 361)
        axis.plot(self.center[0] + self.radius * np.cos(angle), self.center[1] + self.radius * np.sin(angle),
                  color="0.75", linewidth=4.0, zorder=0, label=f"commanded circle (r = {self.radius:g})")


def heading_ticks(x, y, count: int = 12):
    """About ``count`` points evenly spaced along the path's length, and the unit direction of
    travel at each (the path's tangent): (indices, dx, dy)."""
    steps = np.hypot(np.diff(x), np.diff(y))
    length = np.concatenate([[0.0], np.cumsum(steps)])
    if len(x) < 3 or length[-1] <= 0.0:
        return np.array([], dtype=int), np.array([]), np.array([])
    where = np.unique(np.searchsorted(length, np.linspace(0.0, length[-1], count + 2)[1:-1]))
    where = where[(where > 0) & (where < len(x) - 1)]
    dx, dy = x[where + 1] - x[where - 1], y[where + 1] - y[where - 1]
    norm = np.hypot(dx, dy)
    moving = norm > 0
    return where[moving], dx[moving] / norm[moving], dy[moving] / norm[moving]


def legend_beside(axis):
    """The axis's legend to the right of it, outside the data."""
    axis.legend(fontsize=LABEL_SIZE, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, frameon=False)


def _panels(count: int):
    fig, axes = plt.subplots(count, 1, sharex=True, squeeze=False, layout="constrained",
                             figsize=(WIDTH, 1.0 + PANEL_HEIGHT * count))
    return fig, list(axes[:, 0])


def _label(axis, text: str):
    """``text`` as the panel's y-label, wrapped to fit the panel's height."""
    axis.set_ylabel(_wrapped(text, PANEL_HEIGHT * 72 * 0.8), fontsize=LABEL_SIZE)


def _wrapped(text: str, height_points: float) -> str:
    """``text`` broken into lines that fit in ``height_points`` at the label size: the unit
    on a line of its own, the name after its dots (and underscores, if need be)."""
    fits = int(height_points / (0.62 * LABEL_SIZE))
    if len(text) <= fits:
        return text
    cut = max(text.rfind(" ["), text.rfind(" ("))
    name, unit = (text[:cut], text[cut + 1:]) if cut > 0 else (text, "")
    lines = []
    for part in _pieces(name, "."):
        lines += [part] if len(part) <= fits else _pieces(part, "_")
    return "\n".join(_joined(lines, fits) + ([unit] if unit else []))


def _pieces(text: str, after: str) -> list:
    """``text`` cut after each ``after``."""
    return [piece for piece in text.replace(after, after + "\n").split("\n") if piece]


def _joined(pieces: list, fits: int) -> list:
    """The pieces joined into lines of at most ``fits`` characters (a longer piece alone)."""
    lines = []
    for piece in pieces:
        if lines and len(lines[-1]) + len(piece) <= fits:
            lines[-1] += piece
        else:
            lines.append(piece)
    return lines


def _finished(fig, axes, x_label: str, title: str):
    axes[-1].set_xlabel(x_label)
    fig.align_ylabels(axes)
    if title:
        fig.suptitle(title)
    return fig


def save(fig, path: Path):
    """Write ``fig`` as a PNG and free it."""
    try:
        fig.savefig(path, dpi=DPI)
    finally:
        plt.close(fig)
