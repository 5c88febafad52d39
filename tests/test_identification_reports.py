"""What an identification shows (issue 17): the residual analysis as MATLAB's resid, the Bode
plot of the ARX model against the physical one, checked against scipy and python-control;
and ARX to physics on the independent generator's log, the motors' inductance included."""

import subprocess

import control
import numpy as np
import pytest
import yaml
from scipy import signal

from hanging_robot import hanging_log, true_body, true_motor
from helpers import console_script
from singletrack.identification import arx
from singletrack.identification.analysis import BAND, whiteness


def singletrack(*args):
    return subprocess.run([console_script("singletrack"), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def test_whiteness_is_scipys_normalised_correlation():
    rng = np.random.default_rng(3)
    e, u = rng.standard_normal(500), rng.standard_normal(500)
    analysis = whiteness(e, u, lags=10)
    e, u = e - e.mean(), u - u.mean()
    # correlations are at most 1: compared absolutely, as scipy may take the FFT (measured 2026-12-25
    # over 300 seeds with method="fft": at most 1.1e-16 apart, but up to 1.1e-12 relative on values near 0)
    full = signal.correlate(e, e, mode="full")
    np.testing.assert_allclose(analysis.autocorrelation, full[499:510] / full[499], rtol=0, atol=1e-14)
    cross = signal.correlate(e, u, mode="full") / np.sqrt((e @ e) * (u @ u))  # index 499 + k: sum e(t+k) u(t)
    np.testing.assert_allclose(analysis.cross_correlation, cross[489:510], rtol=0, atol=1e-14)
    assert analysis.band == pytest.approx(BAND / np.sqrt(500)) and BAND == pytest.approx(2.5758, abs=1e-4)


def test_whiteness_tells_a_right_model_from_a_short_one():
    """Second-order data with white equation noise: ARX(2,2,1)'s errors are white and free of
    the input; ARX(1,1,1)'s are neither."""
    rng = np.random.default_rng(5)
    u = np.sign(rng.standard_normal(3000))
    y = np.zeros_like(u)
    for k in range(2, len(u)):
        y[k] = 1.5 * y[k - 1] - 0.7 * y[k - 2] + 0.5 * u[k - 1] + 0.25 * u[k - 2] + 0.1 * rng.standard_normal()
    shares = {}
    for orders in ((2, 2, 1), (1, 1, 1)):
        model = arx.estimate(u, y, *orders, 0.01)
        first = model.first()
        shares[orders] = whiteness(y[first:] - model.predict(u, y)[first:], u[first:]).outside()
    # the shares outside the 99 % band, measured 2026-12-25 over seeds 0..999: ARX(2,2,1) at most 0.12
    # (auto) and 0.078 (cross), ARX(1,1,1) at least 0.36 and 0.196 (seed 5: 0.48, 0.235)
    assert shares[(2, 2, 1)]["autocorrelation"] < 0.15 and shares[(2, 2, 1)]["cross_correlation"] < 0.15
    assert shares[(1, 1, 1)]["autocorrelation"] > 0.3 and shares[(1, 1, 1)]["cross_correlation"] > 0.15


@pytest.fixture(scope="module")
def wheel_speed_log(tmp_path_factory):
    """20 s of the independent generator's robot at 10 ms, its wheel speed noise-free, its motors
    linear (without the driver drop), as ARX and the conversion's model are: with the NXT's drop
    the conversion is far off (J_B +57 % under a 1 V PRBS, the README says)."""
    linear = dict(true_motor(), c3=0.0)
    return hanging_log(2, duration=20.0, motors=(linear, linear)).csv(tmp_path_factory.mktemp("log") / "log.csv",
                                                                      "omega_W")


def given(motor=None):
    motor = motor or true_motor()
    body = true_body()
    return ["--set", f"m_B={body['m_B']}", "--set", f"m_W={body['m_W']}", "--set", f"k_W={body['k_W']}",
            *sum((["--set", f"{name}={motor[name]}"] for name in ("k_e", "k_t", "R", "L")), [])]


def test_arx_to_physics_with_the_motors_inductance_and_its_bode_plot(wheel_speed_log, tmp_path):
    result = singletrack("identify", wheel_speed_log, "--model", "arx", "--input", "U", "--output-column", "omega_W",
                         "--orders", "4,4,1", "--physical", "wheel-speed", *given(), "-o", tmp_path)
    assert result.returncode == 0, result.stderr
    values = yaml.safe_load((tmp_path / "parameters.yaml").read_text())["components"]["body"]["parameters"]
    truth = true_body()
    # the log's PRBS moves what the conversion recovers; measured 2026-12-25 over seeds 0..29 (the
    # test's seed 2: J_B 0.75 %, J_W 0.01 %, k_B 0.91 %, l_1 1.7 %), at most 1.5 % (J_B, k_B), 0.015 %
    # (J_W) and 4.9 % (l_1: half the seeds beyond 2 %)
    for name, most in (("J_B", 0.03), ("J_W", 0.002), ("k_B", 0.03), ("l_1", 0.06)):
        assert values[name] == pytest.approx(truth[name], rel=most), name
    report = yaml.safe_load((tmp_path / "arx.json").read_text())
    table = np.genfromtxt(tmp_path / "bode.csv", delimiter=",", names=True)
    omega = table["omega"]
    independent = control.frequency_response(
        control.tf(np.concatenate([[0.0], report["b"]]), np.concatenate([[1.0], report["a"]]),
                   report["sample_period"]), omega)
    np.testing.assert_allclose(table["arx_magnitude"], np.abs(independent.complex).ravel(), rtol=1e-9)
    np.testing.assert_allclose(np.exp(1j * np.radians(table["arx_phase_deg"])),
                               np.exp(1j * np.angle(independent.complex)).ravel(), atol=1e-9)
    assert np.max(np.abs(table["identified_magnitude"] / table["arx_magnitude"] - 1)) < 0.05, \
        "the identified physical model meets the ARX"
    assert np.max(np.abs(table["given_magnitude"] / table["arx_magnitude"] - 1)) > 0.2, "our defaults do not"
    assert (tmp_path / "bode.png").stat().st_size > 5000 and (tmp_path / "arx_resid.png").stat().st_size > 5000
    assert set(report["residuals"]["outside_band"]) == {"autocorrelation", "cross_correlation"}


def test_arx_one_order_short_of_the_inductance_is_refused(wheel_speed_log, tmp_path):
    result = singletrack("identify", wheel_speed_log, "--model", "arx", "--input", "U", "--output-column", "omega_W",
                         "--orders", "3,3,1", "--physical", "wheel-speed", *given(), "-o", tmp_path)
    assert result.returncode == 1
    assert len(result.stderr.strip().splitlines()) == 1 and "give --orders 4,4,1" in result.stderr, result.stderr


def test_fit_percent_is_matlabs_compare():
    """NRMSE fit, 100 (1 - |y - yhat| / |y - mean(y)|): 1 off in 4 samples of 1..4 is 55.28 %."""
    assert arx.fit_percent([1, 2, 3, 4], [1, 2, 3, 5]) == pytest.approx(100 * (1 - 1 / np.sqrt(5)))
    assert arx.fit_percent([1, 2, 3, 4], [2.5] * 4) == 0.0
