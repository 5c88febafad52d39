"""Linear models and LQR design: the thesis's eq. 51/52 reproduced, the analytic models against
the numerical linearisation through the FMUs, and bad design input refused."""

import json
import subprocess

import control
import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from helpers import cli, console_script
from singletrack.design import linearize, models
from singletrack.design.lqr import delayed_discretisation, design
from cosim.errors import UserError


def singletrack(*args):
    return subprocess.run([console_script("singletrack"), *map(str, args)], capture_output=True, text=True,
                          timeout=120)


def test_thesis_model_is_eq51():
    system = models.thesis_reaction_wheel()
    np.testing.assert_allclose(system.A, [[-10.0005, 56.1377, 0.0005], [1, 0, 0], [0.0024, 0, -0.0024]],
                               atol=5e-5)
    np.testing.assert_allclose(system.B.ravel(), [-25.0, 0.0, 108.6957], atol=5e-5)
    assert max(np.real(control.poles(system))) == pytest.approx(4.0075, abs=5e-5)


def test_thesis_gain_gives_eq52():
    system = models.thesis_reaction_wheel()
    closed = system.A - system.B @ models.THESIS_GAIN.reshape(1, 3)
    np.testing.assert_allclose(closed, [[-17.7110, -51.8715, -0.0005], [1, 0, 0], [33.5263, 469.6055, 0.0022]],
                               atol=6e-4)
    np.testing.assert_allclose(sorted(np.linalg.eigvals(closed).real), [-14.0081, -3.6984, -0.0024], atol=5e-4)


def test_design_thesis_json():
    result = singletrack("design", "--thesis", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data) >= {"A", "B", "open_loop_poles", "controllability_rank", "K", "K_discrete",
                         "closed_loop_poles"}
    assert data["controllability_rank"] == 3
    assert max(p[0] for p in data["open_loop_poles"]) == pytest.approx(4.0075, abs=5e-5)
    assert sorted(p[0] for p in data["closed_loop_poles"]) == pytest.approx([-14.0081, -3.6984, -0.0024], abs=5e-4)
    assert all(p[1] == 0 for p in data["closed_loop_poles"])


@pytest.mark.parametrize("name", models.MODELS)
def test_analytic_models_match_the_fmus(name):
    p = models.parameters()
    analytic = models.model(name, p, v=1.0)
    numeric = {"reaction-wheel": linearize.reaction_wheel, "gyroscopic": linearize.gyroscopic,
               "reaction-wheel-motor": linearize.reaction_wheel_motor,
               "planar": lambda: linearize.planar(1.0)}[name]()
    for ours, theirs in ((numeric.A, analytic.A), (numeric.B, analytic.B)):
        scale = np.abs(theirs).max()
        np.testing.assert_allclose(ours, theirs, rtol=1e-4, atol=1e-4 * scale)


def test_lqr_is_optimal_and_stabilising():
    system = models.reaction_wheel(models.parameters())
    result = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.01)
    assert np.all(result.closed_loop_poles.real < 0)
    assert np.all(np.abs(result.closed_loop_poles_discrete) < 1)
    K, _, _ = control.lqr(system.A, system.B, np.diag([1, 100, 0.01]), [[1]])
    np.testing.assert_allclose(result.K, K)


def test_pole_placement():
    system = models.reaction_wheel(models.parameters())
    result = design(system, poles=[-20, -6 + 2j, -6 - 2j])
    np.testing.assert_allclose(sorted(result.closed_loop_poles, key=lambda p: (p.real, p.imag)),
                               [-20, -6 - 2j, -6 + 2j], atol=1e-8)
    np.testing.assert_allclose(sorted(np.abs(result.closed_loop_poles_discrete)),
                               sorted(np.abs(np.exp(np.array([-20, -6 + 2j, -6 - 2j]) * 0.01))), atol=1e-9)


@pytest.mark.parametrize("options, message", [
    (["--Q", "1,2"], "must be 3x3"),
    (["--Q", "1 2 0; 0 1 0; 0 0 1"], "must be symmetric"),
    (["--Q", "1,-1,1"], "positive semidefinite"),
    (["--R", "0"], "positive definite"),
    (["--gain", "1,2"], "give 3 gains"),
    (["--poles=-1,-2"], "give 3 poles"),
    (["--Q", "one,two,three"], "write numbers"),
    (["bogus-model"], "give a model"),
    (["--sample-period", "0.1", "--input-delay", "0.15"], "between 0 and the sample period 0.1 s"),
    (["--input-delay", "0.005", "--thesis"], "a given gain is not redesigned"),
    (["--input-delay-from", "no-such-run"], "no real-time figures"),
])
def test_bad_design_input(options, message):
    code, _, error = cli("design", *options)
    assert code == 1
    assert len(error.strip().splitlines()) == 1 and message in error, error


@pytest.mark.parametrize("delay", [0.0, 0.03, 0.08, 0.1])
def test_delayed_model_is_the_sampled_continuous_system(delay):
    """x[k+1] = Phi x + Gamma_0 u[k] + Gamma_1 u[k-1] against scipy integrating eq. 19 with the
    previous input until ``delay``, then the new one."""
    system = models.reaction_wheel(models.parameters())
    A, B = np.asarray(system.A), np.asarray(system.B)
    x0, previous, new, T = np.array([0.2, 0.05, -3.0]), 0.3, -0.5, 0.1
    Phi, Gamma_0, Gamma_1 = delayed_discretisation(A, B, T, delay)
    x = x0
    for start, end, u in ((0.0, delay, previous), (delay, T, new)):
        if end > start:
            x = solve_ivp(lambda t, x, u=u: A @ x + B[:, 0] * u, (start, end), x, method="DOP853",
                          rtol=1e-12, atol=1e-14).y[:, -1]
    np.testing.assert_allclose(Phi @ x0 + Gamma_0[:, 0] * new + Gamma_1[:, 0] * previous, x, rtol=1e-9, atol=1e-12)


def test_delay_aware_design():
    """No delay: the plain dlqr gain and nothing on the previous input. At Bluetooth's delay (80 ms
    of a 100 ms period) the plain gain of these weights is unstable and the delay-aware one is not;
    the largest |z| of each is the growth per period scipy finds sampling the continuous loop."""
    system = models.reaction_wheel(models.parameters())
    plain = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.1)
    none = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.1, input_delay=0.0)
    np.testing.assert_array_equal(none.K_discrete, plain.K_discrete)
    assert none.K_u_previous == 0.0 and none.blind_poles_discrete is None
    aware = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.1, input_delay=0.08)
    assert max(abs(aware.blind_poles_discrete)) > 1.0 > max(abs(aware.closed_loop_poles_discrete))
    for K, K_u, poles in ((plain.K_discrete, 0.0, aware.blind_poles_discrete),
                          (aware.K_discrete, aware.K_u_previous, aware.closed_loop_poles_discrete)):
        norms = _sampled_loop(system, K.ravel(), K_u, 0.1, 0.08, 40)
        growth = np.exp(np.polyfit(np.arange(20, 40), np.log(norms[20:40]), 1)[0])
        assert growth == pytest.approx(max(abs(poles)), rel=0.05)


def _sampled_loop(system, K, K_u, T, delay, periods):
    """|x| at each sample of the continuous eq. 19 under u[k] = -K x[k] - K_u u[k-1], each u[k]
    acting from ``delay`` after its sample (scipy, DOP853)."""
    A, B = np.asarray(system.A), np.asarray(system.B)[:, 0]
    x, previous, norms = np.array([0.0, 0.05, 0.0]), 0.0, []
    for _ in range(periods):
        norms.append(np.linalg.norm(x))
        u = -K @ x - K_u * previous
        for start, end, acting in ((0.0, delay, previous), (delay, T, u)):
            x = solve_ivp(lambda t, x, v=acting: A @ x + B * v, (start, end), x, method="DOP853",
                          rtol=1e-11, atol=1e-14).y[:, -1]
        previous = u
    return np.array(norms)


def test_input_delay_from_a_measured_run(tmp_path):
    figures = {"robot": {"steps": 80, "command_delay_median_ms": 81.2, "command_delay_p95_ms": 95.0}}
    (tmp_path / "summary.json").write_text(json.dumps({"real_time": {"components": figures}}))
    result = singletrack("design", "--Q", "1,100,0.01", "--sample-period", "0.1", "--input-delay-from",
                         tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    measured = json.loads(result.stdout)
    by_hand = design(models.reaction_wheel(models.parameters()), Q=[1, 100, 0.01], R=[1], sample_period=0.1,
                     input_delay=0.0812)
    assert measured["input_delay"] == pytest.approx(0.0812)
    np.testing.assert_allclose(measured["K_discrete"], by_hand.K_discrete.ravel(), rtol=1e-12)
    assert measured["K_u_previous"] == pytest.approx(by_hand.K_u_previous, rel=1e-12)


def test_uncontrollable_model_is_refused():
    uncontrollable = control.ss([[1, 0], [0, 2]], [[1], [0]], [[1, 0]], [[0]])
    with pytest.raises(UserError, match="not controllable"):
        design(uncontrollable)


def test_gains_file_for_a_scenario(tmp_path):
    target = tmp_path / "gains.yaml"
    result = singletrack("design", "--Q", "1,100,0.01", "-o", target)
    assert result.returncode == 0, result.stderr
    text = target.read_text()
    assert "K_phi_B" in text and "sample_period: 0.01" in text and "K_u_previous" not in text
    delayed = tmp_path / "delayed.yaml"
    assert singletrack("design", "--sample-period", "0.1", "--input-delay", "0.08", "-o", delayed).returncode == 0
    parameters = yaml.safe_load(delayed.read_text())["components"]["controller"]["parameters"]
    assert parameters["input_delay"] == 0.08 and parameters["K_u_previous"] > 0.0


def test_wheel_position_study_fig5(tmp_path):
    """The wheel lower (l_2 < 0) needs less torque (thesis 2.2.3, Fig. 5); with no torque limit
    the peak is the initial -K x0 = -K_phi phi0 of each position's LQR."""
    from singletrack.design.studies import wheel_position, write_wheel_position
    rows = wheel_position([-0.05, 0.0, 0.1])
    peaks = [row["peak_torque"] for row in rows]
    assert peaks[0] < peaks[1] < peaks[2]
    for row in rows:
        assert row["recovered"]
        assert row["peak_torque"] == pytest.approx(abs(row["K"][1]) * 0.1745, rel=1e-6)
    table, figure = write_wheel_position(rows, tmp_path)
    assert len(table.read_text().splitlines()) == 4 and figure.stat().st_size > 5000


@pytest.mark.parametrize("options, message", [
    (["--thesis", "--saturation", "friction"], "use one of torque, back-emf"),
    (["--gain=1,2"], "give 3 gains"),
    ([], "give the gain, --thesis"),
])
def test_bad_roa_input(options, message):
    code, _, error = cli("roa", *options)
    assert code == 1
    assert len(error.strip().splitlines()) == 1 and message in error, error
