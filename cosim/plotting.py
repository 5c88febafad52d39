"""Plots of simulated signals, one panel per signal, units on the axes."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)


def plot_signals(time, signals: dict, units: dict, path: Path, title: str = "",
                 x_label: str = "time [s]", equal_aspect: bool = False):
    """Write a PNG with a panel per signal against ``time`` (or another signal, ``x_label``);
    ``equal_aspect`` for a trajectory, whose axes share a unit."""
    fig, axes = plt.subplots(len(signals), 1, sharex=True, squeeze=False,
                             figsize=(8, 1.6 + 1.4 * len(signals)))
    for axis, (name, values) in zip(axes[:, 0], signals.items()):
        axis.plot(time, values, linewidth=1.0)
        unit = units.get(name)
        axis.set_ylabel(f"{name} [{unit}]" if unit and unit != "1" else name, fontsize=8)
        axis.grid(True, alpha=0.3)
        if equal_aspect:
            axis.set_aspect("equal", adjustable="datalim")
    axes[-1, 0].set_xlabel(x_label)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_comparison(time, panels: dict, units: dict, path: Path, title: str = ""):
    """Write a PNG with one panel per entry of ``panels`` ({panel: {label: values}}), the
    lines of a panel overlaid with a legend (measured against model, say)."""
    fig, axes = plt.subplots(len(panels), 1, sharex=True, squeeze=False, figsize=(8, 1.6 + 2.0 * len(panels)))
    for axis, (name, lines) in zip(axes[:, 0], panels.items()):
        for label, values in lines.items():
            axis.plot(time, values, linewidth=1.0, label=label)
        unit = units.get(name)
        axis.set_ylabel(f"{name} [{unit}]" if unit and unit != "1" else name, fontsize=8)
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
