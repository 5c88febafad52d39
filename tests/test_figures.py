"""Run figures: units on every axis, Integer and Boolean axes as such, no offset notation,
legends outside the data, y-labels that do not overlap, trajectories with equal aspect,
start and end, heading ticks and the reference path; and the README's figures in
docs/figures current against what they are drawn from."""

import importlib.util
import json

import numpy as np
import pytest
from fmpy import read_model_description
from matplotlib.quiver import Quiver

import cosim
from cosim.plotting import Circle, comparison_figure, signals_figure, trajectory_figure
from helpers import cosim_root
from singletrack.sweep import sweep_figure

FIGURES = cosim_root() / "docs" / "figures"


def _make_figures():
    spec = importlib.util.spec_from_file_location("make_figures", FIGURES / "make_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_docs_figures_are_current():
    """Each figure's inputs (scenarios, FMU sources, drawing code) hash as when it was drawn,
    and the PNG is the one drawn then."""
    make = _make_figures()
    manifest = json.loads((FIGURES / "figures.json").read_text())
    assert set(manifest) == set(make.FIGURES), "figures.json lists every figure the script draws"
    for name, figure in make.FIGURES.items():
        assert manifest[name]["inputs_sha256"] == make.inputs_hash(figure), \
            f"docs/figures/{name} is stale: what it is drawn from changed; run python docs/figures/make_figures.py {name}"
        assert manifest[name]["png_sha256"] == make.png_hash(FIGURES / name), \
            f"docs/figures/{name} is not the figure make_figures.py drew; run it again"


def test_the_figures_hash_sees_a_change_to_a_scenario_it_runs(tmp_path, monkeypatch):
    make = _make_figures()
    before = make.inputs_hash(make.FIGURES["circle_following.png"])
    copy = tmp_path / "scenarios"
    import shutil
    shutil.copytree(cosim_root() / "scenarios", copy)
    for code in make.DRAWING:
        (tmp_path / code).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(cosim_root() / code, tmp_path / code)
    monkeypatch.setattr(make, "ROOT", tmp_path)
    assert make.inputs_hash(make.FIGURES["circle_following.png"]) == before
    (copy / "params" / "motion_loop.yaml").write_text((copy / "params" / "motion_loop.yaml").read_text() + "\n")
    assert make.inputs_hash(make.FIGURES["circle_following.png"]) != before, "an included file counts"


def _drawn(fig):
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def test_signal_panels_name_units_tick_integers_and_booleans_and_use_no_offset():
    t = np.linspace(0.0, 2.0, 201)
    signals = {"motor.U": 8.0 * (t > 0.5), "controller_kf.phi_B_hat_with_a_long_name": 16.1498 + 1e-4 * t,
               "encoder.count": np.round(37 * t).astype(np.int32), "body.on_ground": t > 1.2}
    units = {"motor.U": "V", "controller_kf.phi_B_hat_with_a_long_name": "rad"}
    fig = signals_figure(t, signals, units, title="test",
                         kinds={"encoder.count": "Integer", "body.on_ground": "Boolean"})
    renderer = _drawn(fig)
    axes = fig.axes
    labels = [axis.get_ylabel() for axis in axes]
    assert labels[0] == "motor.U [V]"
    assert labels[1].endswith("[rad]") and "\n" in labels[1], "a long label wraps, its unit kept"
    assert labels[2].endswith("(no unit)") and labels[3].endswith("(Boolean)")
    assert axes[-1].get_xlabel() == "time [s]"
    ticks = axes[2].get_yticks()
    assert len(ticks) >= 3 and np.all(ticks == np.round(ticks)), "an Integer axis ticks at whole numbers"
    assert list(axes[3].get_yticks()) == [0, 1]
    assert [label.get_text() for label in axes[3].get_yticklabels()] == ["false", "true"]
    assert axes[1].yaxis.get_major_formatter().get_offset() == "", "no +1.615e1 offset"
    texts = [label.get_text() for label in axes[1].get_yticklabels()]
    assert all(abs(float(text) - 16.1499) < 1e-3 for text in texts if text), f"whole values: {texts}"
    boxes = [axis.yaxis.label.get_window_extent(renderer) for axis in axes]
    for index, (box, axis) in enumerate(zip(boxes, axes)):
        panel = axis.get_window_extent(renderer)
        assert panel.y0 - 2 <= box.y0 and box.y1 <= panel.y1 + 2, f"y-label {index} stays beside its panel"
        assert not any(box.overlaps(other) for other in boxes[index + 1:]), "y-labels do not overlap"


def test_a_comparison_keeps_its_legend_outside_the_data_and_the_first_line_visible():
    t = np.linspace(0.0, 1.0, 50)
    fig = comparison_figure(t, {"gyro.counts": {"measured": np.sin(t), "model": np.sin(t)}}, {"gyro.counts": "1"})
    renderer = _drawn(fig)
    axis = fig.axes[0]
    legend = axis.get_legend().get_window_extent(renderer)
    assert not legend.overlaps(axis.get_window_extent(renderer)), "the legend stands beside the axes"
    measured, model = axis.get_lines()
    assert measured.get_linewidth() > model.get_linewidth() and measured.get_zorder() < model.get_zorder()
    assert axis.get_ylabel() == "gyro.counts [1]"


def test_a_trajectory_has_equal_aspect_start_end_heading_ticks_and_its_reference(fmu_dir, tmp_path):
    """The planar kinematics at a constant steering angle: the path lies on the circle of
    radius a / tan(alpha) (the kinematics' own law, eq. 35), the heading ticks point along the
    FMU's heading theta, and the run draws the trajectory with its reference."""
    fmu = fmu_dir / "PlanarKinematics.fmu"
    wheelbase = next(float(v.start) for v in read_model_description(fmu).modelVariables if v.name == "a")
    radius = wheelbase / np.tan(0.2)
    scenario = {"components": {"k": {"fmu": str(fmu), "start": {"alpha": 0.2}}},
                "inputs": {"k.v_cmd": {"signal": "constant", "value": 1.0},
                           "k.alpha_cmd": {"signal": "constant", "value": 0.2}},
                "experiment": {"stop": 6.0, "step": 0.01},
                "record": {"variables": ["k.x", "k.y", "k.theta"]},
                "plots": [{"title": "circle", "file": "trajectory.png", "x": "k.x", "signals": ["k.y"],
                           "reference": {"circle": {"center": [0.0, float(radius)], "radius": float(radius)}}}]}
    results = cosim.run(scenario, tmp_path)
    assert results.summary["files"]["plots"] == ["trajectory.png"] and (tmp_path / "trajectory.png").stat().st_size
    data = results.data
    x, y = data["k.x"], data["k.y"]
    assert np.max(np.abs(np.hypot(x, y - radius) - radius)) < 1e-9
    fig = trajectory_figure(x, y, "k.x [m]", "k.y [m]", reference=Circle((0.0, radius), radius))
    _drawn(fig)
    axis = fig.axes[0]
    assert axis.get_aspect() == 1.0
    assert (axis.get_xlabel(), axis.get_ylabel()) == ("k.x [m]", "k.y [m]")
    lines = {line.get_label().split(" (")[0]: line for line in axis.get_lines()}
    assert set(lines) == {"commanded circle", "path", "start", "end"}
    assert lines["start"].get_xydata().tolist() == [[x[0], y[0]]] and lines["end"].get_xydata().tolist() == [[x[-1], y[-1]]]
    ring = lines["commanded circle"].get_xydata()
    assert np.allclose(np.hypot(ring[:, 0], ring[:, 1] - radius), radius)
    quiver = next(c for c in axis.collections if isinstance(c, Quiver))
    where = [int(np.argmin(np.hypot(x - px, y - py))) for px, py in quiver.get_offsets()]
    assert len(where) >= 8
    heading = np.arctan2(quiver.V, quiver.U)
    assert np.allclose(np.angle(np.exp(1j * (heading - data["k.theta"][where]))), 0.0, atol=0.02), \
        "the ticks point where the robot heads"
    assert axis.get_legend().get_window_extent().x0 >= axis.get_window_extent().x1


def test_a_reference_on_a_plot_against_time_is_refused(fmu_dir):
    scenario = {"components": {"k": {"fmu": str(fmu_dir / "PlanarKinematics.fmu")}},
                "experiment": {"stop": 1.0, "step": 0.01},
                "plots": [{"signals": ["k.y"], "reference": {"circle": {"center": [0, 1], "radius": 1}}}]}
    with pytest.raises(cosim.ScenarioError, match=r"plots\[0\]: a reference path is drawn on a trajectory; give x"):
        cosim.run(scenario)


@pytest.mark.parametrize("monte_carlo", [False, True])
def test_a_sweep_figure_names_units_and_shows_whole_values(monte_carlo):
    """The issue's sweep.png: final wheel speeds 16.1498 to 16.1506 rad/s, once with a +1.615e1 offset."""
    rows = [{"motor.R": r, "figure": 16.1506 - 0.0009 * (r - 6.0), "status": "ok"} for r in np.linspace(6.0, 6.9, 10)]
    fig = sweep_figure(rows, ["motor.R"], ("final", "body.omega_W"), monte_carlo,
                       {"motor.R": "Ohm", "body.omega_W": "rad/s"})
    _drawn(fig)
    axis = fig.axes[0]
    figure_axis, label = (axis.xaxis, axis.get_xlabel()) if monte_carlo else (axis.yaxis, axis.get_ylabel())
    assert label == "final of body.omega_W [rad/s]"
    assert axis.get_ylabel() == "runs" if monte_carlo else axis.get_xlabel() == "motor.R [Ohm]"
    assert figure_axis.get_major_formatter().get_offset() == ""
    texts = [tick.get_text() for tick in figure_axis.get_ticklabels() if tick.get_text()]
    assert all(abs(float(text) - 16.15) < 0.01 for text in texts), texts
    if monte_carlo:
        counts = axis.get_yticks()
        assert np.all(counts == np.round(counts)), "runs are counted in whole numbers"
