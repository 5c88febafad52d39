"""A design report (the document of :func:`.analysis.analyse`) as text and as a pole-zero
map, and the folder ``singletrack design`` writes: gains.yaml, design.json, design.txt,
design.png."""

import json
import math
from pathlib import Path

import yaml

from cosim.errors import UserError
from cosim.result_folder import make_folder

DISCRETISATION = ("discrete: control.dlqr on the zero-order-hold model at T = {T:g} s with Q and R unchanged "
                  "(not MATLAB's lqrd, which weighs the continuous cost over each period: other Q, R and a cross "
                  "term)")
NOISE_UNITS = {"gyro_noise": "counts", "bias_random_walk": "counts/sqrt(s)", "torque_noise": "N m",
               "disturbance_torque": "N m", "disturbance_time": "s"}


def text(document: dict) -> str:
    """The report a control engineer reads: labelled matrices, weights, poles with damping,
    margins at the plant input, the Kalman filter."""
    d, states, T = document, document["states"], document["sample_period"]
    lines = [f"model {d['model']} ({d['method']}), input {d['input']}, output {d['output']}"]
    if d["Q"] is not None:  # LQR
        lines.append("continuous: control.lqr(A, B, Q, R); " + DISCRETISATION.format(T=T))
    if d["input_delay"]:
        lines.append(f"input delay {d['input_delay']:g} s: the discrete model carries the previous command "
                     f"u_previous as a state (" + ("unweighted" if d["Q"] is not None else "its pole at z = 0")
                     + "); the gain acts on it too")
    lines += ["", matrix("A", d["continuous"]["A"], states, states), matrix("B", d["continuous"]["B"], states,
                                                                             [d["input"]]),
              matrix("C", d["C"], [d["output"]], states)]
    if d["Q"] is not None:
        weighted = states[:len(d["Q"])]  # the planar model's: its controllable part
        lines += [matrix("Q", d["Q"], weighted, weighted), matrix("R", d["R"], [d["input"]], [d["input"]])]
    lines += [f"open-loop poles (controllability rank {d['controllability_rank']} of {len(states)}):",
              poles(d["open_loop_poles"]), ""]
    for kind, loop in (("continuous", "K (sI - A)^-1 B"), ("discrete", "K (zI - Ad)^-1 Bd")):
        part = d[kind]
        lines.append(f"{kind} design, u = -K x" + (f" (T = {T:g} s)" if kind == "discrete" else ""))
        if kind == "discrete":
            lines += [matrix("Ad", part["A"], part["states"], part["states"]),
                      matrix("Bd", part["B"], part["states"], [d["input"]])]
        lines.append(matrix("K", part["K"], [d["input"]], part["states"]))
        if part["S"] is not None:
            lines.append(matrix("S (Riccati solution)", part["S"], part["states"], part["states"]))
        lines += ["closed-loop poles:", poles(part["poles"], discrete=kind == "discrete"),
                  f"margins at the plant input, L = {loop}: {margin_line(part['margins'])}"]
        if kind == "discrete" and part["blind_poles"] is not None:
            radius = max(math.hypot(*z) for z in part["blind_poles"])
            lines.append(f"the delay-blind gain (this design without the delay) under the delay: largest |z| "
                         f"{radius:.4f} ({'stable' if radius < 1 else 'unstable'}); poles "
                         + ", ".join(_complex(z) for z in part["blind_poles"]))
        lines.append("")
    if d["kalman"]:
        lines += kalman_lines(d["kalman"], T)
    return "\n".join(lines).rstrip() + "\n"


def kalman_lines(kalman: dict, T: float) -> list[str]:
    states, measured = kalman["states"], kalman["measurements"]
    noise = ", ".join(f"{name} {value:g} {NOISE_UNITS[name]}" for name, value in kalman["noise"].items())
    return [f"Kalman filter of the BalanceController (estimator kalman, voltage_law {kalman['voltage_law']}, "
            f"T = {T:g} s; the FMU's {noise})",
            matrix("C (y = C x)", kalman["C"], measured, states),
            "noise covariances: Q = diag(" + ", ".join(f"{row[i]:.4g}" for i, row in enumerate(kalman["Q"]))
            + "), R = diag(" + ", ".join(f"{row[i]:.4g}" for i, row in enumerate(kalman["R"])) + ")",
            matrix("M (the FMU's gain: x = x_predicted + M (y - C x_predicted))", kalman["M"], states, measured),
            matrix("L = Ad M (control.dlqe's gain)", kalman["L"], states, measured),
            "estimator poles, eig(Ad - L C):", poles(kalman["poles"], discrete=True)]


def matrix(name: str, values, rows: list, columns: list) -> str:
    """``name =`` and the matrix with its rows' and columns' labels."""
    width = max(12, *(len(c) + 2 for c in columns))
    label = max(len(r) for r in rows) + 2
    lines = [f"{name} =", " " * label + "".join(f"{c:>{width}}" for c in columns)]
    lines += [f"{r:<{label}}" + "".join(f"{v:>{width}.5g}" for v in row) for r, row in zip(rows, values)]
    return "\n".join("  " + line for line in lines)[2:]


def poles(rows: list, discrete: bool = False) -> str:
    """A table of poles with their damping ratio and natural frequency (and |z|)."""
    head = f"  {'pole':<26}" + (f"{'|z|':>9}" if discrete else "") + f"{'damping':>10}{'wn [rad/s]':>13}"
    lines = [head]
    for row in rows:
        radius = f"{math.hypot(*row['pole']):>9.4f}" if discrete else ""
        zeta = "-" if row["zeta"] is None else f"{row['zeta']:.3f}"
        lines.append(f"  {_complex(row['pole']):<26}{radius}{zeta:>10}{row['wn']:>13.4g}")
    return "\n".join(lines)


def margin_line(margins: dict) -> str:
    """The stable range of gain factors, the phase margin and the delay margin on one line."""
    def factor(g):
        return f"x{g['factor']:.3g} ({20 * math.log10(g['factor']):+.2f} dB, at {g['frequency']:.4g} rad/s)"
    low, high = margins["gain_lower"], margins["gain_upper"]
    line = f"gain from {factor(low) if low else '0'} to {factor(high) if high else 'infinity'}"
    others = [g for g in margins["gain"] if g not in (low, high)]
    if others:
        line += " (further phase crossings: " + ", ".join(f"x{g['factor']:.3g} at {g['frequency']:.4g} rad/s"
                                                          for g in others) + ")"
    if margins["phase_deg"] is None:
        return line + "; no gain crossover (no phase or delay margin)"
    line += (f"; phase {margins['phase_deg']:.1f} deg at {margins['crossover_frequency']:.4g} rad/s; "
             f"delay margin {margins['delay_margin']:.4g} s")
    if "delay_margin_periods" in margins:
        line += f" ({margins['delay_margin_periods']:.3g} sample periods)"
    return line


def _complex(value) -> str:
    real, imag = value
    return f"{real:.4f}" if abs(imag) < 1e-12 else f"{real:.4f}{imag:+.4f}j"


def pole_zero_map(document: dict):
    """The figure: the s-plane (open-loop poles and zeros, the continuous closed loop) and the
    z-plane (the discrete closed loop, the delay-blind gain's, the estimator's) with the unit
    circle. Returns the matplotlib figure."""
    from cosim.plotting import plt
    fig, (s_plane, z_plane) = plt.subplots(1, 2, figsize=(11, 5.2))
    d = document
    _points(s_plane, [p["pole"] for p in d["open_loop_poles"]], "x", "grey", "open-loop poles")
    _points(s_plane, d["zeros"], "o", "grey", f"zeros ({d['input']} to {d['output']})", filled=False)
    _points(s_plane, [p["pole"] for p in d["continuous"]["poles"]], "x", "tab:blue", "closed loop (continuous)")
    s_plane.axvline(0.0, color="black", linewidth=0.6)
    s_plane.set(xlabel="real part [1/s]", ylabel="imaginary part [rad/s]", title="s-plane")
    angle = [2 * math.pi * k / 200 for k in range(201)]
    z_plane.plot([math.cos(a) for a in angle], [math.sin(a) for a in angle], color="black", linewidth=0.6,
                 label="unit circle")
    _points(z_plane, [p["pole"] for p in d["discrete"]["poles"]], "x", "tab:blue", "closed loop (discrete)")
    if d["discrete"]["blind_poles"] is not None:
        _points(z_plane, d["discrete"]["blind_poles"], "x", "tab:red", "delay-blind gain under the delay")
    if d["kalman"]:
        _points(z_plane, [p["pole"] for p in d["kalman"]["poles"]], "+", "tab:green", "Kalman estimator")
    z_plane.set(xlabel="real part", ylabel="imaginary part", title=f"z-plane (T = {d['sample_period']:g} s)")
    for axis in (s_plane, z_plane):
        axis.axhline(0.0, color="black", linewidth=0.6)
        axis.grid(True, alpha=0.3)
        axis.set_aspect("equal", adjustable="datalim")
        axis.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    delay = f", input delay {d['input_delay']:g} s" if d["input_delay"] else ""
    fig.suptitle(f"Pole-zero map: {d['model']}, {d['method']}{delay}")
    fig.tight_layout()
    return fig


def _points(axis, values, marker, color, label, filled=True):
    if values:
        axis.scatter([v[0] for v in values], [v[1] for v in values], marker=marker, s=60, label=label,
                     color=color if filled else "none", edgecolors=color if not filled else None, linewidths=1.5)


def write_folder(folder: Path, document: dict, gains: dict) -> list[Path]:
    """gains.yaml (the parameter file a scenario includes), design.json, design.txt and design.png."""
    folder = make_folder(folder)
    files = {"gains.yaml": f"# written by singletrack design ({document['method']})\n" + yaml.safe_dump(gains),
             "design.json": json.dumps(document, indent=1) + "\n", "design.txt": text(document)}
    from cosim.plotting import plt
    try:
        for name, content in files.items():
            (folder / name).write_text(content)
        figure = pole_zero_map(document)
        try:
            figure.savefig(folder / "design.png", dpi=110)
        finally:
            plt.close(figure)
    except OSError as error:
        raise UserError(f"cannot write {error.filename or folder}: {error.strerror}; give a folder you can "
                        f"write to") from None
    return [folder / name for name in (*files, "design.png")]
