"""singletrack.design: LQR and placement on systems with closed-form answers, the thesis model."""

import math

import control
import numpy as np
import pytest

from cosim.errors import UserError
from singletrack.design import models
from singletrack.design.lqr import delayed_discretisation, design


def ss(A, B):
    A, B = np.atleast_2d(A).astype(float), np.atleast_2d(B).astype(float)
    n = A.shape[0]
    return control.ss(A, B, np.eye(n), np.zeros((n, B.shape[1])))


DOUBLE_INTEGRATOR = ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]])


def test_lqr_of_the_double_integrator_is_one_root_three():
    # Riccati by hand for Q = I, R = 1: p12 = 1, p22 = sqrt(3), K = [p12, p22]
    result = design(DOUBLE_INTEGRATOR, Q=[1.0, 1.0], R=[1.0])
    np.testing.assert_allclose(result.continuous.K, [[1.0, math.sqrt(3.0)]], rtol=1e-10)
    # s^2 + sqrt(3) s + 1: poles (-sqrt(3) +- j) / 2
    poles = sorted(result.continuous.E, key=lambda p: p.imag)
    np.testing.assert_allclose(poles, [(-math.sqrt(3) - 1j) / 2, (-math.sqrt(3) + 1j) / 2], atol=1e-10)
    assert result.method == "LQR" and result.controllability_rank == 2


@pytest.mark.parametrize("a, b, q, r", [(2.0, 1.0, 3.0, 0.5), (-1.0, 2.0, 1.0, 4.0), (0.0, 1.0, 9.0, 1.0)])
def test_scalar_lqr_continuous_and_discrete_closed_forms(a, b, q, r):
    T = 0.05
    result = design(ss([[a]], [[b]]), Q=[q], R=[r], sample_period=T)
    # continuous Riccati 2 a P - b^2 P^2 / r + q = 0, K = b P / r
    P = r * (a + math.sqrt(a * a + b * b * q / r)) / (b * b)
    assert result.continuous.K[0, 0] == pytest.approx(b * P / r, rel=1e-10)
    assert result.continuous.E[0].real == pytest.approx(-math.sqrt(a * a + b * b * q / r), rel=1e-10)
    # the zero-order hold: Ad = e^{aT}, Bd = b (e^{aT} - 1) / a (b T for a = 0)
    Ad = math.exp(a * T)
    Bd = b * (math.expm1(a * T) / a if a else T)
    # discrete Riccati P = q + Ad^2 P - (Ad Bd P)^2 / (r + Bd^2 P), as a quadratic in P
    A2, B1, C0 = Bd * Bd, r - r * Ad * Ad - q * Bd * Bd, -q * r
    Pd = (-B1 + math.sqrt(B1 * B1 - 4 * A2 * C0)) / (2 * A2)
    assert result.discrete.K[0, 0] == pytest.approx(Bd * Pd * Ad / (r + Bd * Bd * Pd), rel=1e-9)
    assert abs(result.discrete.E[0]) < 1


def test_placement_on_the_double_integrator_by_hand():
    # s^2 + k2 s + k1 = (s + 1)(s + 2) = s^2 + 3 s + 2
    result = design(DOUBLE_INTEGRATOR, poles=[-1.0, -2.0], sample_period=0.1)
    np.testing.assert_allclose(result.continuous.K, [[2.0, 3.0]], rtol=1e-10)
    np.testing.assert_allclose(sorted(result.continuous.E.real), [-2.0, -1.0], atol=1e-10)
    np.testing.assert_allclose(sorted(np.abs(result.discrete.E)),
                               [math.exp(-0.2), math.exp(-0.1)], rtol=1e-10)
    assert result.method == "pole placement"


def test_placement_on_the_body_gives_the_characteristic_polynomial():
    system = models.reaction_wheel(models.parameters())
    result = design(system, poles=[-20.0, -6 + 2j, -6 - 2j])
    closed = np.asarray(system.A) - np.asarray(system.B) @ result.continuous.K
    # (s + 20)((s + 6)^2 + 4) = s^3 + 32 s^2 + 280 s + 800
    np.testing.assert_allclose(np.poly(closed), [1.0, 32.0, 280.0, 800.0], rtol=1e-8)


def characteristic_polynomial(p):
    """det(sI - A) of eq. 19, expanded by hand:
    s^3 + (c + d) s^2 + (c d - e - f h) s - e d with c = (k_B + k_W)/J_B, d = h = k_W/J_W,
    e = g M / J_B, f = k_W / J_B."""
    M = p["m_B"] * p["l_1"] + p["m_W"] * (p["l_1"] + p["l_2"])
    c, d = (p["k_B"] + p["k_W"]) / p["J_B"], p["k_W"] / p["J_W"]
    e, f, h = p["g"] * M / p["J_B"], p["k_W"] / p["J_B"], p["k_W"] / p["J_W"]
    return [1.0, c + d, c * d - e - f * h, -e * d]


def test_the_thesis_model_has_its_unstable_pole():
    system = models.thesis_reaction_wheel()
    p = {**models.BODY, "g": 9.81}
    np.testing.assert_allclose(np.poly(np.asarray(system.A)), characteristic_polynomial(p), rtol=1e-12)
    roots = np.roots(characteristic_polynomial(p))
    unstable = roots[roots.real > 0]
    assert len(unstable) == 1 and abs(unstable[0].imag) < 1e-12
    # without the tiny wheel friction: s^2 + (k_B/J_B) s - g M / J_B = 0
    M = 2.1 * 0.109
    approx = (-10.0 + math.sqrt(100.0 + 4 * 9.81 * M / 0.04)) / 2
    assert unstable[0].real == pytest.approx(approx, abs=1e-3)
    assert unstable[0].real == pytest.approx(4.0075, abs=5e-5), "docs/thesis-errata.md"
    open_loop = models.reaction_wheel(models.parameters())
    assert max(np.linalg.eigvals(np.asarray(open_loop.A)).real) == pytest.approx(4.0065, abs=5e-5)


def test_the_motor_model_adds_the_back_emf_damping():
    p = models.parameters()
    plain, motor = models.reaction_wheel(p), models.reaction_wheel_motor(p)
    c = p["n_motors"] * p["k_t"] * p["k_e"] / p["R"]  # the back-EMF damping n k_t k_e / R
    difference = np.asarray(motor.A) - np.asarray(plain.A)
    # tau = v - c (omega_W - omega_B): column omega_B gets +c B, column omega_W gets -c B
    np.testing.assert_allclose(difference[:, 0], c * np.asarray(plain.B).ravel(), rtol=1e-12)
    np.testing.assert_allclose(difference[:, 2], -c * np.asarray(plain.B).ravel(), rtol=1e-12)
    np.testing.assert_allclose(difference[:, 1], 0.0)


def test_delayed_discretisation_scalar_closed_form():
    a, b, T, delay = -3.0, 2.0, 0.1, 0.03
    Phi, G0, G1 = delayed_discretisation(np.array([[a]]), np.array([[b]]), T, delay)
    assert Phi[0, 0] == pytest.approx(math.exp(a * T), rel=1e-12)
    assert G0[0, 0] == pytest.approx(b * math.expm1(a * (T - delay)) / a, rel=1e-12)
    assert G1[0, 0] == pytest.approx(math.exp(a * (T - delay)) * b * math.expm1(a * delay) / a, rel=1e-12)
    assert G0[0, 0] + G1[0, 0] == pytest.approx(b * math.expm1(a * T) / a, rel=1e-12), "together: the ZOH"


def test_bad_design_input_is_refused():
    system = models.reaction_wheel(models.parameters())
    with pytest.raises(UserError, match=r"Q: the weight must be 3x3 \(or 3 diagonal values\), not 2x2"):
        design(system, Q=[1.0, 2.0])
    with pytest.raises(UserError, match="R: the weight must be positive definite"):
        design(system, R=[0.0])
    with pytest.raises(UserError, match="Q: the weight must be symmetric"):
        design(system, Q=[[1, 1, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(UserError, match="poles: give 3 poles for this 3-state model, not 2"):
        design(system, poles=[-1.0, -2.0])
    with pytest.raises(UserError, match="the sample period must be positive"):
        design(system, sample_period=0.0)
    with pytest.raises(UserError, match="the delay must be between 0 and the sample period"):
        design(system, sample_period=0.01, input_delay=0.02)
    with pytest.raises(UserError, match=r"not controllable from its input \(controllability rank 1 of 2\)"):
        design(ss([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [0.0]]))
