"""The phase portrait of ``singletrack roa`` (roa.json, roa.txt, roa.png): the recoverable set's
edges against the lean from rest, the static torque bound and fresh co-simulations either side
of each edge; their point symmetry; the figure's edges against the JSON's."""

import json
import math

import pytest

from helpers import cli
from singletrack.design import models, roa, roa_portrait
from test_roa import MASS_MOMENT_G, TAU_MAX

TOLERANCE = 2e-3  # rad, coarse: the tests' runs take seconds
RATES = [-1.5, 0.0, 1.5]  # rad/s


@pytest.fixture(scope="module")
def portrait(tmp_path_factory):
    """What ``singletrack roa --thesis`` writes on a coarse grid: (roa.json, the folder)."""
    folder = tmp_path_factory.mktemp("roa")
    code, out, err = cli("roa", "--thesis", "--portrait", "--rates", "3", "--max-rate", "1.5", "--tolerance", str(TOLERANCE),
                         "--boundary-tolerance", str(TOLERANCE), "-o", folder)
    assert code == 0, err
    assert out.splitlines()[-1] == f"written to {folder}: roa.json, roa.txt, roa.png"
    return json.loads((folder / "roa.json").read_text()), folder


def edges(document, saturation):
    return document["portrait"]["saturations"][saturation]["edges"]


def test_the_grid_is_what_was_asked(portrait):
    document, _ = portrait
    assert document["portrait"]["lean_rates"] == RATES
    assert list(document["portrait"]["saturations"]) == list(roa.SATURATIONS)
    for saturation in roa.SATURATIONS:
        assert [row["omega_B"] for row in edges(document, saturation)] == RATES


@pytest.mark.parametrize("saturation", roa.SATURATIONS)
def test_the_edge_at_rest_is_the_largest_recoverable_lean_from_rest(portrait, saturation):
    document, _ = portrait
    from_rest = roa.max_recoverable(models.THESIS_GAIN, saturation, tolerance=TOLERANCE)
    at_rest = next(row for row in edges(document, saturation) if row["omega_B"] == 0.0)
    assert at_rest["phi_B_max"] == pytest.approx(from_rest, abs=TOLERANCE)
    assert at_rest["phi_B_min"] == pytest.approx(-from_rest, abs=TOLERANCE)
    printed = next(result for result in document["from_rest"] if result["saturation"] == saturation)
    assert printed["max_angle_rad"] == from_rest, "the same bisection"


def test_the_torque_edge_at_rest_is_the_static_bound(portrait):
    document, _ = portrait
    bound = math.asin(2 * TAU_MAX / MASS_MOMENT_G)
    assert document["static_torque_bound_rad"] == pytest.approx(bound, rel=1e-4)
    at_rest = next(row for row in edges(document, "torque") if row["omega_B"] == 0.0)
    assert bound - 0.005 < at_rest["phi_B_max"] <= bound


@pytest.mark.parametrize("saturation", roa.SATURATIONS)
def test_each_edge_recovers_just_inside_and_falls_just_outside(portrait, saturation):
    """Fresh co-simulations (not the prepared system of the search) two tolerances either side."""
    document, _ = portrait
    for row in edges(document, saturation):
        for key, side in (("phi_B_max", 1), ("phi_B_min", -1)):
            lean, rate = row[key], row["omega_B"]
            assert roa.recovers(lean - side * 2 * TOLERANCE, models.THESIS_GAIN, saturation, rate=rate), (key, rate)
            assert not roa.recovers(lean + side * 2 * TOLERANCE, models.THESIS_GAIN, saturation, rate=rate), \
                (key, rate)


@pytest.mark.parametrize("saturation", roa.SATURATIONS)
def test_the_edges_are_point_symmetric_as_the_loop_is_odd(portrait, saturation):
    """(phi, omega) -> (-phi, -omega): the smallest lean at omega is minus the largest at -omega."""
    rows = {row["omega_B"]: row for row in edges(portrait[0], saturation)}
    for rate, row in rows.items():
        assert row["phi_B_min"] == pytest.approx(-rows[-rate]["phi_B_max"], abs=TOLERANCE), rate
    assert rows[-1.5]["phi_B_max"] > rows[0.0]["phi_B_max"] > rows[1.5]["phi_B_max"], \
        "a start falling back towards upright recovers from further out"


def test_the_trajectories_start_either_side_of_their_edge(portrait):
    document, _ = portrait
    found = document["portrait"]["saturations"]["back-emf"]
    starts = {(row["omega_B"], row[key]) for row in found["edges"] for key in ("phi_B_max", "phi_B_min")}
    assert len(found["trajectories"]) == 2 * len(starts)
    for trajectory in found["trajectories"]:
        rate, lean = trajectory["omega_B"][0], trajectory["phi_B"][0]
        assert min(abs(lean - phi) for omega, phi in starts if omega == rate) <= TOLERANCE + 1e-5
        assert trajectory["recovered"] == (abs(trajectory["phi_B"][-1]) < 0.01)


@pytest.mark.parametrize("guess", [0.1, 0.5], ids=["short", "beyond"])
def test_a_wrong_guess_costs_runs_not_the_edge(guess):
    """A guess whose margin does not bracket the edge leaves the bisection the rest of the way."""
    from_rest = roa.max_recoverable(models.THESIS_GAIN, "torque", tolerance=TOLERANCE)
    found = roa.edge(models.THESIS_GAIN, "torque", tolerance=TOLERANCE, guess=guess)
    assert found["lean"] == pytest.approx(from_rest, abs=TOLERANCE)
    assert found["recovered"]["phi_B"][0] == pytest.approx(found["lean"], abs=1e-5)
    assert found["fell"]["phi_B"][0] == pytest.approx(found["lean"], abs=TOLERANCE + 1e-5)


def test_the_figure_draws_the_json_s_edges(portrait):
    document, folder = portrait
    assert (folder / "roa.png").stat().st_size > 20000
    fig = roa_portrait.figure(document)
    for axis, saturation in zip(fig.axes, roa.SATURATIONS):
        assert axis.get_xlabel() == "lean phi_B [rad]" and axis.get_ylabel() == "lean rate omega_B [rad/s]"
        for key in ("phi_B_max", "phi_B_min"):
            line = next(line for line in axis.get_lines() if line.get_gid() == key)
            assert list(line.get_xdata()) == [row[key] for row in edges(document, saturation)]
            assert list(line.get_ydata()) == RATES


def test_the_text_lists_the_edges(portrait):
    document, folder = portrait
    lines = (folder / "roa.txt").read_text().splitlines()
    for saturation in roa.SATURATIONS:
        row = edges(document, saturation)[0]
        table = lines[lines.index(saturation) + 2].split()
        assert [float(x) for x in table] == pytest.approx([row["omega_B"], row["phi_B_min"], row["phi_B_max"]],
                                                          abs=1e-4)


@pytest.mark.parametrize("options, message", [
    (["--rates", "1"], "--rates 1 --max-rate 3: give at least 2 lean rates"),
    (["--max-rate", "0"], "a positive largest rate"),
])
def test_a_bad_grid_is_one_line(options, message):
    code, _, error = cli("roa", "--thesis", *options)
    assert code == 1
    assert len(error.strip().splitlines()) == 1 and message in error, error


def test_a_folder_that_cannot_be_made_is_one_line_before_the_search(tmp_path):
    taken = tmp_path / "a_file"
    taken.write_text("")
    code, out, error = cli("roa", "--thesis", "--portrait", "-o", taken / "roa")
    assert code == 1 and out == ""
    assert error.strip().splitlines() == [f"singletrack: cannot create the result folder {taken / 'roa'}: Not a "
                                          f"directory; give a folder you can write to"]
