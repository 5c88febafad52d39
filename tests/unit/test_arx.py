"""singletrack.identification.arx: exact recovery from noise-free data, the fit figure by hand,
order selection on exact and on noisy data."""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from cosim.errors import UserError
from singletrack.identification.arx import ROUND_OFF, Arx, estimate, fit_percent, regressors, select

A_TRUE = (-1.5, 0.7)  # y(k) - 1.5 y(k-1) + 0.7 y(k-2) = ...: poles of modulus sqrt(0.7)
B_TRUE = (1.0, 0.5)  # ... = 1.0 u(k-1) + 0.5 u(k-2)


def arx221(u):
    y = np.zeros(len(u))
    for k in range(2, len(u)):
        y[k] = -A_TRUE[0] * y[k - 1] - A_TRUE[1] * y[k - 2] + B_TRUE[0] * u[k - 1] + B_TRUE[1] * u[k - 2]
    return y


def excitation(n=400, seed=3):
    return np.random.default_rng(seed).choice([-1.0, 1.0], n)


def test_least_squares_recovers_an_exact_arx221():
    u = excitation()
    y = arx221(u)
    model = estimate(u, y, 2, 2, 1, sample_period=0.01)
    np.testing.assert_allclose(model.a, A_TRUE, atol=1e-10)
    np.testing.assert_allclose(model.b, B_TRUE, atol=1e-10)
    assert model.loss < 1e-20
    assert (model.na, model.nb, model.nk, model.parameters, model.sample_period) == (2, 2, 1, 4, 0.01)


def test_the_exact_model_predicts_and_simulates_the_data():
    u = excitation()
    y = arx221(u)
    model = Arx(2, 2, 1, np.array(A_TRUE), np.array(B_TRUE), 0.01, 1.0, 1.0)
    np.testing.assert_allclose(model.predict(u, y), y, atol=1e-12)
    np.testing.assert_allclose(model.simulate(u, y[:2]), y, atol=1e-9)
    assert fit_percent(y[2:], model.simulate(u, y[:2])[2:]) == pytest.approx(100.0, abs=1e-6)


def test_a_longer_delay_is_recovered_too():
    u = excitation(300, seed=5)
    y = np.zeros(len(u))
    for k in range(3, len(u)):  # y(k) = 0.8 y(k-1) + 2 u(k-3): ARX(1, 1, 3)
        y[k] = 0.8 * y[k - 1] + 2.0 * u[k - 3]
    model = estimate(u, y, 1, 1, 3, 0.1)
    np.testing.assert_allclose(model.a, [-0.8], atol=1e-12)
    np.testing.assert_allclose(model.b, [2.0], atol=1e-12)


def test_the_offset_is_estimated_and_predicted_with():
    u = excitation()
    y = arx221(u) + lfilter([1.0], [1.0, *A_TRUE], np.full(len(u), 0.3))  # c = 0.3 in every equation
    model = estimate(u, y, 2, 2, 1, 0.01, offset=True)
    assert model.offset == pytest.approx(0.3, abs=1e-10) and model.parameters == 5 and model.exact
    np.testing.assert_allclose(model.predict(u, y), y, atol=1e-9)
    assert not estimate(u, y, 2, 2, 1, 0.01).exact, "without c the constant is an error"


def test_regressor_rows_by_hand():
    u = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    y = np.array([10.0, 20.0, 30.0, 40.0, 50.0])
    Z, target = regressors(u, y, 2, 2, 1)
    # first row at k = 2: [-y(1), -y(0), u(1), u(0)]
    np.testing.assert_array_equal(Z, [[-20, -10, 2, 1], [-30, -20, 3, 2], [-40, -30, 4, 3]])
    np.testing.assert_array_equal(target, [30, 40, 50])


def test_fit_percent_by_hand():
    y = np.array([1.0, 2.0, 3.0])
    assert fit_percent(y, y) == 100.0
    assert fit_percent(y, np.full(3, 2.0)) == 0.0, "the mean alone explains nothing"
    # |y - yhat| = 1, |y - mean| = sqrt(2)
    assert fit_percent(y, [1.0, 2.0, 2.0]) == pytest.approx(100 * (1 - 1 / math.sqrt(2)))
    assert fit_percent(y, [3.0, 2.0, 1.0]) == pytest.approx(-100.0), "worse than the mean is negative"


def test_the_criteria_are_matlabs_normalised_forms():
    model = Arx(2, 1, 1, np.zeros(2), np.zeros(1), 0.01, loss=math.e ** -3, output_variance=1.0)
    assert model.criterion("aic", 300) == pytest.approx(-3 + 2 * 3 / 300)
    assert model.criterion("mdl", 300) == pytest.approx(-3 + 3 * math.log(300) / 300)
    assert not model.exact


def test_a_loss_of_round_off_is_floored_so_exact_models_tie():
    """Two exact models whose losses differ by the BLAS's round-off have one criterion value."""
    models = [Arx(2, 1, 1, np.zeros(2), np.zeros(1), 0.01, loss=loss, output_variance=4.0)
              for loss in (1e-31, 3e-29)]
    assert models[0].criterion("mdl", 300) == models[1].criterion("mdl", 300)
    assert models[0].criterion("mdl", 300) == pytest.approx(math.log(4.0 * ROUND_OFF) + 3 * math.log(300) / 300)
    assert all(model.exact for model in models)


SYSTEMS = {  # true orders (na, nb, nk): (A's coefficients from a_0 = 1, B's from b_0, the delay's zeros first)
    (2, 2, 1): ([1, -1.5, 0.7], [0, 0.5, 0.25]),
    (1, 1, 3): ([1, -0.8], [0, 0, 0, 2.0]),
    (1, 2, 0): ([1, -0.9], [1.0, 0.5]),  # direct feedthrough
    (3, 2, 2): ([1, -1.2, 0.5, -0.1], [0, 0, 1.0, -0.4]),
}


def arx_data(orders, noise, seed, samples=2000):
    """A PRBS through the true system, with white equation noise of standard deviation ``noise``.
    RandomState's streams are frozen across numpy releases (Generator's are not promised)."""
    a, b = SYSTEMS[orders]
    random = np.random.RandomState(seed)
    u = np.sign(random.standard_normal(samples))
    return u, lfilter(b, a, u) + lfilter([1.0], a, noise * random.standard_normal(samples))


@pytest.mark.parametrize("criterion", ["mdl", "aic"])
@pytest.mark.parametrize("orders", SYSTEMS)
def test_exact_data_give_the_true_orders(orders, criterion):
    """Every structure containing the true one fits to round-off; the smallest of them wins,
    whichever has the smallest raw loss on this BLAS."""
    u, y = arx_data(orders, 0.0, seed=0)
    chosen = select(u, y, 0.01, criterion)
    assert (chosen.na, chosen.nb, chosen.nk) == orders and chosen.exact
    np.testing.assert_allclose(chosen.a, SYSTEMS[orders][0][1:], atol=1e-9)


@pytest.mark.parametrize("orders", SYSTEMS)
def test_noisy_data_give_the_true_orders_by_mdl(orders):
    for seed in range(5):
        chosen = select(*arx_data(orders, 0.1, seed), 0.01)
        assert (chosen.na, chosen.nb, chosen.nk) == orders and not chosen.exact, f"seed {seed}"


def test_aic_over_fits_where_mdl_does_not():
    """Why MDL is the default: on 20 noisy records of ARX(2,2,1), AIC picks a larger structure in
    about half (measured: 9 of 20), MDL in at most one."""
    records = [arx_data((2, 2, 1), 0.1, seed) for seed in range(20)]
    wrong = {criterion: sum((m.na, m.nb, m.nk) != (2, 2, 1) for m in (select(u, y, 0.01, criterion)
                                                                       for u, y in records))
             for criterion in ("mdl", "aic")}
    assert wrong["mdl"] <= 1 and wrong["aic"] >= 5, wrong


def test_estimate_refuses_what_it_cannot_fit():
    u = excitation(100)
    with pytest.raises(UserError, match="the input is constant"):
        estimate(np.ones(100), arx221(np.ones(100)), 2, 2, 1, 0.01)
    with pytest.raises(UserError, match="10 samples are too few for na=2, nb=2, nk=1: need at least 18"):
        estimate(u[:10], arx221(u[:10]), 2, 2, 1, 0.01)
    with pytest.raises(UserError, match="need na >= 0, nb >= 1, nk >= 0"):
        estimate(u, arx221(u), 2, 0, 1, 0.01)
    with pytest.raises(UserError, match="the output is constant"):
        estimate(u, np.full(100, 2.0), 2, 2, 1, 0.01)
