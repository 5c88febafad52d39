"""The folder ``singletrack roa`` writes: the recoverable lean from rest and the phase portrait
of the closed loop in the (phi_B, omega_B) plane, per saturation model: the recoverable set's
edges (for each initial lean rate of a grid, the largest and the smallest recoverable initial
lean, the wheel at rest) and the trajectories from just inside and just outside each edge.

roa.json holds it all (:func:`document`), roa.txt the tables (:func:`text`), roa.png the
portrait (:func:`figure`, drawn from the document alone).
"""

import json
from pathlib import Path

import numpy as np

from cosim.errors import UserError
from cosim.result_folder import make_folder


def lean_rates(max_rate: float, count: int) -> list[float]:
    """``count`` initial lean rates from -``max_rate`` to ``max_rate``, rad/s."""
    return [float(rate) for rate in np.linspace(-max_rate, max_rate, count)]


def document(from_rest: list[dict], edges: dict, rates: list[float], tolerance: float, static_bound: float) -> dict:
    """roa.json: ``from_rest`` (what the command prints), and per saturation the portrait's
    ``edges`` (one row a lean rate: phi_B_max, phi_B_min, None where no lean recovers) and
    ``trajectories``. ``edges`` maps (saturation, rate, side) to :func:`roa.edge`'s result."""
    saturations = list(dict.fromkeys(saturation for saturation, _, _ in edges))
    portrait = {}
    for saturation in saturations:
        rows, trajectories = [], []
        for rate in rates:
            upper, lower = edges[saturation, rate, 1], edges[saturation, rate, -1]
            rows.append({"omega_B": rate, "phi_B_max": upper["lean"], "phi_B_min": lower["lean"]})
            for found in (upper, lower):
                trajectories += [{"recovered": outcome == "recovered", **found[outcome]}
                                 for outcome in ("recovered", "fell") if found[outcome]]
        portrait[saturation] = {"edges": rows, "trajectories": trajectories}
    return {"from_rest": from_rest, "static_torque_bound_rad": static_bound,
            "portrait": {"tolerance_rad": tolerance, "lean_rates": rates, "wheel": "at rest (omega_W = 0)",
                         "saturations": portrait}}


def text(document: dict) -> str:
    """roa.txt: the leans from rest, then each saturation's edges against the lean rate."""
    lines = [from_rest_text(document["from_rest"]),
             f"static torque bound asin(n tau_max / (M g)): {document['static_torque_bound_rad']:.4f} rad"]
    portrait = document["portrait"]
    lines.append(f"\nrecoverable initial leans against the initial lean rate (wheel {portrait['wheel']}), "
                 f"to {portrait['tolerance_rad']:g} rad:")
    for saturation, found in portrait["saturations"].items():
        lines += [f"\n{saturation}", f"{'omega_B [rad/s]':>16} {'phi_B min [rad]':>16} {'phi_B max [rad]':>16}"]
        for row in found["edges"]:
            lines.append(f"{row['omega_B']:16.3f} {_lean(row['phi_B_min'])} {_lean(row['phi_B_max'])}")
    return "\n".join(lines) + "\n"


def from_rest_text(from_rest: list[dict]) -> str:
    """The lines ``singletrack roa`` prints: the largest recoverable lean from rest per saturation."""
    return "\n".join(f"{result['saturation']:<9} max recoverable lean {result['max_angle_rad']:.4f} rad "
                     f"({result['max_angle_deg']:.2f} deg), {result['motors']} motor(s), K = {result['gain']}"
                     for result in from_rest)


def _lean(value) -> str:
    return f"{'none recovers':>16}" if value is None else f"{value:16.4f}"


def figure(document: dict):
    """roa.png: a panel per saturation, phi_B against omega_B, the recoverable band between
    its edges, the trajectories from just inside (recovered) and just outside (fell) each
    edge (the edges are made of trajectories: a start on an edge stays on it), and for
    ``torque`` the static bound at rest."""
    from cosim.plotting import plt
    portrait = document["portrait"]
    saturations = portrait["saturations"]
    fig, panels = plt.subplots(1, len(saturations), figsize=(5.6 * len(saturations), 5.6), squeeze=False)
    for axis, (saturation, found) in zip(panels[0], saturations.items()):
        rows = [row for row in found["edges"] if row["phi_B_max"] is not None]
        rates = [row["omega_B"] for row in rows]
        axis.fill_betweenx(rates, [row["phi_B_min"] for row in rows], [row["phi_B_max"] for row in rows],
                           color="tab:blue", alpha=0.12, label="recoverable initial states")
        for key, label in (("phi_B_max", "largest recoverable lean"), ("phi_B_min", "smallest recoverable lean")):
            axis.plot([row[key] for row in rows], rates, "o-", color="tab:blue", markersize=4, linewidth=2.5,
                      alpha=0.5, label=label, gid=key)
        for trajectory in found["trajectories"]:
            axis.plot(trajectory["phi_B"], trajectory["omega_B"], "-" if trajectory["recovered"] else "--",
                      linewidth=0.8, color="tab:green" if trajectory["recovered"] else "tab:red")
        axis.plot([], [], "-", color="tab:green", linewidth=0.8, label="recovered (from just inside)")
        axis.plot([], [], "--", color="tab:red", linewidth=0.8, label="fell (from just outside)")
        if saturation == "torque":
            bound = document["static_torque_bound_rad"]
            axis.plot([-bound, bound], [0.0, 0.0], "k|", markersize=14, label="static torque bound")
        width = max(abs(row[key]) for row in rows for key in ("phi_B_max", "phi_B_min")) if rows else 0.5
        axis.set_xlim(-1.3 * width, 1.3 * width)
        axis.set_ylim(-1.3 * portrait["lean_rates"][-1], 1.3 * portrait["lean_rates"][-1])
        axis.axhline(0.0, color="black", linewidth=0.5)
        axis.axvline(0.0, color="black", linewidth=0.5)
        axis.grid(True, alpha=0.3)
        axis.set(xlabel="lean phi_B [rad]", ylabel="lean rate omega_B [rad/s]", title=f"saturation: {saturation}")
        axis.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    gain = document["from_rest"][0]
    fig.suptitle(f"Phase portrait of the closed loop, K = {gain['gain']}, {gain['motors']} motor(s), "
                 f"the wheel at rest at the start", fontsize=10)
    fig.tight_layout()
    return fig


def write_folder(folder: Path, document: dict) -> list[Path]:
    """roa.json, roa.txt and roa.png in ``folder``; one line if it cannot be written."""
    from cosim.plotting import save
    folder = make_folder(folder)
    files = {"roa.json": json.dumps(document) + "\n", "roa.txt": text(document)}
    try:
        for name, content in files.items():
            (folder / name).write_text(content)
        save(figure(document), folder / "roa.png")
    except OSError as error:
        raise UserError(f"cannot write {error.filename or folder}: {error.strerror}; give a folder you can "
                        f"write to") from None
    return [folder / name for name in (*files, "roa.png")]
