"""ARX models by least squares (thesis eq. 38-41), as MATLAB's System Identification Toolbox
writes them:

    y(k) + a_1 y(k-1) + ... + a_na y(k-na) = b_1 u(k-nk) + ... + b_nb u(k-nk-nb+1) + e(k)

``fit`` is MATLAB's ``compare`` figure, 100 (1 - |y - yhat| / |y - mean(y)|) in percent.
"""

from dataclasses import dataclass
from itertools import product

import numpy as np

from cosim.errors import UserError


@dataclass
class Arx:
    na: int
    nb: int
    nk: int
    a: np.ndarray  # a_1 .. a_na
    b: np.ndarray  # b_1 .. b_nb
    sample_period: float
    loss: float  # mean squared one-step prediction error on the identification data

    @property
    def parameters(self) -> int:
        return self.na + self.nb

    def aic(self, samples: int) -> float:
        """Akaike's information criterion, MATLAB's normalised form: log(V) + 2 d / N."""
        return float(np.log(self.loss) + 2 * self.parameters / samples)

    def predict(self, u, y):
        """One-step-ahead prediction from measured outputs."""
        u, y = np.asarray(u, float), np.asarray(y, float)
        start = self.first()
        prediction = y.copy()
        for k in range(start, len(y)):
            prediction[k] = self._step(u, y, k)
        return prediction

    def simulate(self, u, y_initial):
        """Simulation from the input alone (the first outputs taken from ``y_initial``)."""
        u = np.asarray(u, float)
        start = self.first()
        y = np.zeros(len(u))
        y[:start] = np.asarray(y_initial, float)[:start]
        for k in range(start, len(u)):
            y[k] = self._step(u, y, k)
        return y

    def first(self) -> int:
        """The first sample the model predicts (the earlier ones start it)."""
        return max(self.na, self.nk + self.nb - 1)

    def _step(self, u, y, k):
        past = y[k - self.na:k][::-1] if self.na else np.zeros(0)
        inputs = u[k - self.nk - self.nb + 1:k - self.nk + 1][::-1]
        return -self.a @ past + self.b @ inputs


def regressors(u, y, na, nb, nk):
    """Z and the targets of eq. 40 (y = Z theta + e)."""
    start = max(na, nk + nb - 1)
    rows = len(y) - start
    Z = np.empty((rows, na + nb))
    for i in range(na):
        Z[:, i] = -y[start - 1 - i:len(y) - 1 - i]
    for j in range(nb):
        Z[:, na + j] = u[start - nk - j:len(u) - nk - j]
    return Z, y[start:]


def estimate(u, y, na, nb, nk, sample_period) -> Arx:
    """Least squares (eq. 41, solved by QR rather than the normal equations)."""
    u, y = np.asarray(u, float), np.asarray(y, float)
    if na < 0 or nb < 1 or nk < 0:
        raise UserError(f"orders na={na}, nb={nb}, nk={nk}: need na >= 0, nb >= 1, nk >= 0")
    start = max(na, nk + nb - 1)
    if len(y) - start < 4 * (na + nb):
        raise UserError(f"{len(y)} samples are too few for na={na}, nb={nb}, nk={nk}: need at least "
                        f"{start + 4 * (na + nb)}")
    if np.ptp(u) == 0:
        raise UserError("the input is constant: it excites nothing; record with a varying input (PRBS)")
    Z, target = regressors(u, y, na, nb, nk)
    theta, *_ = np.linalg.lstsq(Z, target, rcond=None)
    residual = target - Z @ theta
    return Arx(na, nb, nk, theta[:na], theta[na:], sample_period, float(np.mean(residual ** 2)))


def select(u, y, sample_period, max_order=4, max_delay=3) -> Arx:
    """The orders with the smallest AIC on the data, as MATLAB's ``selstruc(arxstruc(...), 'aic')``."""
    best = None
    for na, nb, nk in product(range(1, max_order + 1), range(1, max_order + 1), range(0, max_delay + 1)):
        model = estimate(u, y, na, nb, nk, sample_period)
        if best is None or model.aic(len(y)) < best.aic(len(y)):
            best = model
    return best


def fit_percent(y, estimate_of_y) -> float:
    y, estimate_of_y = np.asarray(y, float), np.asarray(estimate_of_y, float)
    return float(100.0 * (1.0 - np.linalg.norm(y - estimate_of_y) / np.linalg.norm(y - y.mean())))
