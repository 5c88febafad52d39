"""Linear models and LQR design: the thesis's eq. 51/52 reproduced, the analytic models against
the numerical linearisation through the FMUs, and bad design input refused."""

import json
import math
import subprocess
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg
import yaml
from scipy.integrate import solve_ivp

from fmus.nxt_motor import MOTOR_IN_DESIGN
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


def test_design_thesis_json(tmp_path):
    result = singletrack("design", "--thesis", "--json", "-o", tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data == json.loads((tmp_path / "design.json").read_text())
    assert data["controllability_rank"] == 3 and data["states"] == ["omega_B", "phi_B", "omega_W"]
    assert max(p["pole"][0] for p in data["open_loop_poles"]) == pytest.approx(4.0075, abs=5e-5)
    closed = data["continuous"]["poles"]
    assert sorted(p["pole"][0] for p in closed) == pytest.approx([-14.0081, -3.6984, -0.0024], abs=5e-4)
    assert all(p["pole"][1] == 0 and p["zeta"] == 1.0 for p in closed)
    np.testing.assert_allclose(data["continuous"]["K"], [models.THESIS_GAIN])
    assert data["method"] == "given gain" and data["Q"] is None and data["continuous"]["S"] is None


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
    """design() gives python-control's (K, S, E): lqr's, and dlqr's on python-control's own ZOH model."""
    system = models.reaction_wheel(models.parameters())
    result = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.01)
    assert np.all(result.continuous.E.real < 0)
    assert np.all(np.abs(result.discrete.E) < 1)
    Q = np.diag([1, 100, 0.01])
    sampled = control.c2d(system, 0.01, "zoh")
    for ours, theirs in ((result.continuous, control.lqr(system.A, system.B, Q, [[1]])),
                         (result.discrete, control.dlqr(sampled.A, sampled.B, Q, [[1]]))):
        K, S, E = ours
        np.testing.assert_allclose(K, theirs[0], rtol=1e-10)
        np.testing.assert_allclose(S, theirs[1], rtol=1e-10)
        np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(theirs[2]), rtol=1e-9)


def test_pole_placement():
    system = models.reaction_wheel(models.parameters())
    result = design(system, poles=[-20, -6 + 2j, -6 - 2j])
    np.testing.assert_allclose(sorted(result.continuous.E, key=lambda p: (p.real, p.imag)),
                               [-20, -6 - 2j, -6 + 2j], atol=1e-8)
    np.testing.assert_allclose(sorted(np.abs(result.discrete.E)),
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
    np.testing.assert_array_equal(none.discrete.K, plain.discrete.K)
    assert none.discrete.K.shape == (1, 3) and none.blind_poles is None
    aware = design(system, Q=[1, 100, 0.01], R=[1], sample_period=0.1, input_delay=0.08)
    assert aware.discrete_system.state_labels[-1] == "u_previous"
    assert max(abs(aware.blind_poles)) > 1.0 > max(abs(aware.discrete.E))
    for K, poles in ((np.append(plain.discrete.K, 0.0), aware.blind_poles), (aware.discrete.K, aware.discrete.E)):
        norms = _sampled_loop(system, K.ravel()[:3], K.ravel()[3], 0.1, 0.08, 40)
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
    code, out, err = cli("design", "--Q", "1,100,0.01", "--sample-period", "0.1", "--input-delay-from", tmp_path,
                         "--json", "-o", tmp_path / "design")
    assert code == 0, err
    measured = json.loads(out)
    by_hand = design(models.reaction_wheel(models.parameters()), Q=[1, 100, 0.01], R=[1], sample_period=0.1,
                     input_delay=0.0812)
    assert measured["input_delay"] == pytest.approx(0.0812)
    assert measured["discrete"]["states"] == ["omega_B", "phi_B", "omega_W", "u_previous"]
    np.testing.assert_allclose(measured["discrete"]["K"], by_hand.discrete.K, rtol=1e-12)


def test_uncontrollable_model_is_refused():
    uncontrollable = control.ss([[1, 0], [0, 2]], [[1], [0]], [[1, 0]], [[0]])
    with pytest.raises(UserError, match="not controllable"):
        design(uncontrollable)


def test_design_writes_its_folder(tmp_path):
    """-o names a folder: the gains a scenario includes, the report as JSON and text, the figure;
    without -o the folder is results/design_<model> under the working directory."""
    result = subprocess.run([console_script("singletrack"), "design", "--Q", "1,100,0.01"], capture_output=True,
                            text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    folder = tmp_path / "results" / "design_reaction-wheel"
    assert result.stdout.endswith(f"written to {Path('results') / 'design_reaction-wheel'}: gains.yaml, "
                                  f"design.json, design.txt, design.png\n")
    assert (folder / "design.txt").read_text() in result.stdout
    assert (folder / "design.png").read_bytes()[:4] == b"\x89PNG"
    text = (folder / "gains.yaml").read_text()
    assert "K_phi_B" in text and "sample_period: 0.01" in text and "K_u_previous" not in text
    K = json.loads((folder / "design.json").read_text())["discrete"]["K"][0]
    assert yaml.safe_load(text)["components"]["controller"]["parameters"]["K_phi_B"] == K[1]
    code, _, err = cli("design", "--sample-period", "0.1", "--input-delay", "0.08", "-o", tmp_path / "delayed")
    assert code == 0, err
    parameters = yaml.safe_load((tmp_path / "delayed" / "gains.yaml").read_text())["components"]["controller"]
    assert parameters["parameters"]["input_delay"] == 0.08 and parameters["parameters"]["K_u_previous"] > 0.0


def test_a_folder_that_cannot_be_written_is_one_line(tmp_path):
    """The report is printed all the same; the line names the file in the way."""
    (tmp_path / "design.json").mkdir()
    code, out, err = cli("design", "-o", tmp_path)
    assert code == 1 and out.startswith("model reaction-wheel (LQR)")
    assert err.strip().splitlines() == [f"singletrack: cannot write {tmp_path / 'design.json'}: Is a directory; "
                                        f"give a folder you can write to"]


BLUETOOTH = ["reaction-wheel-motor", "--sample-period", "0.1", "--input-delay", "0.087"]  # the HIL loop's design


@pytest.fixture(scope="module")
def bluetooth(tmp_path_factory):
    """The report of the Bluetooth loop's design (motors in the model, 100 ms, 87 ms delay) as
    ``--json`` prints it, and its folder."""
    folder = tmp_path_factory.mktemp("design")
    code, out, err = cli("design", *BLUETOOTH, "--json", "-o", folder)
    assert code == 0, err
    return json.loads(out), folder


def _array(values):
    return np.array(values, dtype=float)


def _damp(system):
    """control.damp's rows sorted as the report sorts them (by natural frequency)."""
    wn, zeta, poles = control.damp(system, doprint=False)
    order = np.argsort(wn, kind="stable")
    return wn[order], zeta[order], poles[order]


def test_the_report_is_python_control_s_design(bluetooth):
    """K, S from control.lqr on eq. 19 with the motors, and control.dlqr on the ZOH model (Phi is
    scipy's expm of A T) with Q and R unchanged; the poles with control.damp's damping and
    natural frequency; the text says how the discrete design was made."""
    data, folder = bluetooth
    system = models.reaction_wheel_motor(models.parameters())
    Q, R = np.diag([1.0, 100.0, 0.01]), np.array([[1.0]])
    assert data["states"] == list(system.state_labels) and data["input"] == "v" and data["output"] == "phi_B"
    np.testing.assert_allclose(data["Q"], Q)
    np.testing.assert_allclose(data["R"], R)
    continuous, discrete = data["continuous"], data["discrete"]
    K, S, _ = control.lqr(system.A, system.B, Q, R)
    np.testing.assert_allclose(continuous["K"], K, rtol=1e-10)
    np.testing.assert_allclose(continuous["S"], S, rtol=1e-10)
    Ad, Bd = _array(discrete["A"]), _array(discrete["B"])
    np.testing.assert_allclose(Ad[:3, :3], scipy.linalg.expm(np.asarray(system.A) * 0.1), rtol=1e-10)
    Kd, Sd, _ = control.dlqr(Ad, Bd, scipy.linalg.block_diag(Q, 0.0), R)
    np.testing.assert_allclose(discrete["K"], Kd, rtol=1e-9)
    np.testing.assert_allclose(discrete["S"], Sd, rtol=1e-9)
    for part, closed in ((continuous, control.ss(system.A - system.B @ K, system.B, np.eye(3), 0)),
                         (discrete, control.ss(Ad - Bd @ Kd, Bd, np.eye(4), 0, 0.1))):
        wn, zeta, poles = _damp(closed)
        rows = part["poles"]
        np.testing.assert_allclose([r["wn"] for r in rows], wn, rtol=1e-7)
        np.testing.assert_allclose([r["zeta"] for r in rows], zeta, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose([complex(*r["pole"]) for r in rows], poles, rtol=1e-7, atol=1e-12)
    report = (folder / "design.txt").read_text()
    assert "control.dlqr on the zero-order-hold model at T = 0.1 s with Q and R unchanged (not MATLAB's lqrd" in report
    assert "\n                omega_B       phi_B     omega_W\n  omega_B " in report, "A's rows and columns labelled"


@pytest.mark.parametrize("kind", ["continuous", "discrete"])
def test_the_margins_are_the_loop_s_broken_at_the_plant_input(bluetooth, kind):
    """Against control.stability_margins of L = K (sI - A)^-1 B (or z), the delay margin its phase
    margin over the crossover frequency; the closed loop A - k B K is stable for the gain factors
    k between the lower and upper gain margins and not beyond (the discrete loop's upper one is at
    pi/T, which stability_margins misses); a discrete loop tolerates the whole sample periods of
    extra delay its margin says, and not one more."""
    part = bluetooth[0][kind]
    A, B, K = _array(part["A"]), _array(part["B"]), _array(part["K"])
    dt = 0.1 if kind == "discrete" else 0
    gm, pm, _, wpc, wgc, _ = control.stability_margins(control.ss(A, B, K, 0, dt))
    margins = part["margins"]
    assert margins["phase_deg"] == pytest.approx(pm, rel=1e-9)
    assert margins["crossover_frequency"] == pytest.approx(wgc, rel=1e-9)
    assert margins["delay_margin"] == pytest.approx(math.radians(pm) / wgc, rel=1e-9)
    assert margins["gain_lower"] == pytest.approx({"factor": gm, "frequency": wpc}, rel=1e-4)

    def stable(factor):
        poles = np.linalg.eigvals(A - factor * B @ K)
        return bool(np.all(np.abs(poles) < 1)) if dt else bool(np.all(poles.real < 0))
    lower = margins["gain_lower"]["factor"]
    upper = margins["gain_upper"]["factor"] if dt else 1e3
    assert dt or margins["gain_upper"] is None, "the continuous LQR has no upper gain limit"
    assert all(stable(k) for k in np.geomspace(lower * 1.001, upper * 0.999, 50))
    assert not stable(lower * 0.999) and (not stable(upper * 1.001) if dt else True)
    if dt:
        periods = margins["delay_margin_periods"]
        for extra in (math.floor(periods), math.ceil(periods)):  # u[k] acting ``extra`` periods later still
            delayed = control.ss(A, B, K, 0, dt) * control.tf([1], [1] + [0] * extra, dt)
            closed = control.feedback(control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), 1, dt),
                                      delayed)
            assert bool(np.all(np.abs(closed.poles()) < 1)) == (extra < periods)


def test_the_kalman_gain_is_the_controller_s_and_dlqe_s(bluetooth, load):
    """The report's filter is control.dlqe's on the FMU's model (eq. 19 with the motors, as the
    design's A; its hold scipy's expm); the built BalanceController's first estimate is its
    gain M times the first measurement."""
    kalman = bluetooth[0]["kalman"]
    A, Ad, C, Q, R, M = (_array(kalman[name]) for name in ("A", "Ad", "C", "Q", "R", "M"))
    np.testing.assert_allclose(A[:3, :3], models.reaction_wheel_motor(models.parameters()).A, rtol=1e-12)
    p = models.parameters()
    assert A[0, 5] == pytest.approx(1 / p["J_B"]) and A[5, 5] < 0, "the lean torque moves the body and decays"
    np.testing.assert_allclose(Ad, scipy.linalg.expm(A * 0.1), rtol=1e-9, atol=1e-12)
    L, P, E = control.dlqe(Ad, np.eye(len(Ad)), C, Q, R)
    np.testing.assert_allclose(kalman["L"], L, rtol=1e-7, atol=1e-9 * np.abs(L).max())
    np.testing.assert_allclose(Ad @ M, L, rtol=1e-7, atol=1e-9 * np.abs(L).max())
    np.testing.assert_allclose(kalman["P"], P, rtol=1e-7, atol=1e-9 * np.abs(P).max())
    reported = np.sort_complex(np.array([complex(*row["pole"]) for row in kalman["poles"]]))
    np.testing.assert_allclose(reported, np.sort_complex(E), rtol=1e-7, atol=1e-10)
    fmu = load("BalanceController", estimator=1, sample_period=0.1, input_delay=0.087, voltage_law=MOTOR_IN_DESIGN,
               calibration_time=0.0, gyro_offset=595.0, gyro_counts=605, encoder_count=5)
    y = np.array([10 / fmu.get("gyro_sensitivity"), 5 * 2 * math.pi / fmu.get("counts_per_revolution")])
    estimate = fmu.get_many(["omega_B_hat", "phi_B_hat", "omega_W_hat", "bias_hat"])
    np.testing.assert_allclose(estimate, (M @ y)[[0, 1, 2, 4]], rtol=1e-9)


def test_the_planar_report_is_strict_json_and_its_loop_the_controllable_part_s(tmp_path):
    """The steering angle's pole at s = 0 has no damping ratio (null, not NaN) and does not enter the
    loop at the plant input: the planar model's margins are the reaction wheel's with the same weights."""
    def refuse(constant):
        raise AssertionError(f"{constant} is no JSON")
    reports = {}
    for model in ("planar", "reaction-wheel"):
        code, out, err = cli("design", model, "--json", "-o", tmp_path / model)
        assert code == 0, err
        reports[model] = json.loads(out, parse_constant=refuse)
    planar = reports["planar"]
    assert planar["controllability_rank"] == 3 and planar["states"][-1] == "alpha"
    assert [row["zeta"] for row in planar["continuous"]["poles"] if row["pole"] == [0.0, 0.0]] == [None]
    for kind in ("continuous", "discrete"):
        ours, wheel = (_margin_numbers(report[kind]["margins"]) for report in reports.values())
        np.testing.assert_allclose(ours, wheel, rtol=1e-6, atol=1e-12)


def _margin_numbers(margins):
    ends = [margins[side]["factor"] if margins[side] else math.inf for side in ("gain_lower", "gain_upper")]
    return [value for gain in margins["gain"] for value in gain.values()] + ends + [
        margins[name] for name in ("phase_deg", "crossover_frequency", "delay_margin")]


def test_the_figure_draws_the_report_s_poles(bluetooth):
    """The s-plane holds the continuous closed loop's eigenvalues, the z-plane the discrete ones,
    the delay-blind gain's and the estimator's, computed here with numpy and control.dlqe."""
    from singletrack.design.report import pole_zero_map
    data = bluetooth[0]
    figure = pole_zero_map(data)
    drawn = {(axis.get_title(), c.get_label()): c.get_offsets() for axis in figure.axes for c in axis.collections}
    continuous, discrete, kalman = data["continuous"], data["discrete"], data["kalman"]
    blind_K = np.append(design(models.reaction_wheel_motor(models.parameters()), Q=[1, 100, 0.01], R=[1],
                               sample_period=0.1).discrete.K, 0.0)
    expected = {
        ("s-plane", "closed loop (continuous)"): np.linalg.eigvals(_array(continuous["A"]) - _array(continuous["B"])
                                                                   @ _array(continuous["K"])),
        ("z-plane (T = 0.1 s)", "closed loop (discrete)"): np.linalg.eigvals(_array(discrete["A"]) - _array(
            discrete["B"]) @ _array(discrete["K"])),
        ("z-plane (T = 0.1 s)", "delay-blind gain under the delay"): np.linalg.eigvals(
            _array(discrete["A"]) - _array(discrete["B"]) @ blind_K[None, :]),
        ("z-plane (T = 0.1 s)", "Kalman estimator"): control.dlqe(_array(kalman["Ad"]), np.eye(6), _array(kalman["C"]),
                                                                  _array(kalman["Q"]), _array(kalman["R"]))[2]}
    for key, poles in expected.items():
        points = drawn[key][:, 0] + 1j * drawn[key][:, 1]
        np.testing.assert_allclose(np.sort_complex(points), np.sort_complex(poles), rtol=1e-7, atol=1e-10)
    from cosim.plotting import plt
    plt.close(figure)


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
