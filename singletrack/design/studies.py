"""Design studies over the robot's geometry.

``wheel_position``: thesis Fig. 5, the torque needed to recover from 10 degrees against the
height of the reaction wheel above the body's centre of mass (l_2). For each position the
body's inertia about the ground follows the parallel-axis theorem,
J_B(l_2) = J_B(0) + m_W ((l_1 + l_2)^2 - l_1^2), the LQR is designed anew with the same
weights, and the closed loop is co-simulated without a torque limit; the peak is measured.
"""

import csv
from pathlib import Path

import control
import numpy as np

import cosim
from cosim.plotting import plot_signals
from cosim.result_folder import make_folder

from . import models
from .roa import closed_loop


def wheel_position(l2_values, angle=0.1745, Q=(0.1, 10.0, 0.001), R=1.0, horizon=3.0, progress=None) -> list[dict]:
    """One row per wheel position: l_2, J_B, the LQR gain and the peak torque (N m);
    ``progress(n)`` is told how many are done."""
    rows = []
    base = models.parameters()
    for l_2 in l2_values:
        p = dict(base, l_2=float(l_2))
        p["J_B"] = base["J_B"] + p["m_W"] * ((p["l_1"] + l_2) ** 2 - p["l_1"] ** 2)
        system = models.reaction_wheel(p)
        K, _, _ = control.lqr(system.A, system.B, np.diag(Q), [[R]])
        loop = closed_loop(K.ravel(), "torque", torque_limit=1e3, horizon=horizon, angle=angle,
                           body={"l_2": float(l_2), "J_B": p["J_B"]})
        data = cosim.run(loop, progress=False).data
        rows.append({"l_2": float(l_2), "J_B": p["J_B"], "K": K.ravel().tolist(),
                     "peak_torque": float(np.abs(data["feedback.tau"]).max()),
                     "recovered": bool(abs(data["body.phi_B"][-1]) < 0.01)})
        if progress:
            progress(len(rows))
    return rows


def write_wheel_position(rows, folder: Path) -> tuple[Path, Path]:
    """The study as ``wheel_position.csv`` and ``wheel_position.png`` in ``folder``."""
    make_folder(folder)
    table = folder / "wheel_position.csv"
    with table.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["l_2", "J_B", "K_omega_B", "K_phi_B", "K_omega_W", "peak_torque", "recovered"])
        for row in rows:
            writer.writerow([row["l_2"], row["J_B"], *row["K"], row["peak_torque"], int(row["recovered"])])
    figure = folder / "wheel_position.png"
    plot_signals([r["l_2"] for r in rows], {"peak torque": [r["peak_torque"] for r in rows]},
                 {"peak torque": "N.m"}, figure, title="Peak torque to recover from 10 deg (Fig. 5)",
                 x_label="l_2, wheel above the centre of mass [m]")
    return table, figure
