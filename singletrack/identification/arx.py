"""ARX models by least squares (thesis eq. 38-41), as MATLAB's System Identification Toolbox
writes them:

    y(k) + a_1 y(k-1) + ... + a_na y(k-na) = b_1 u(k-nk) + ... + b_nb u(k-nk-nb+1) + c + e(k)

with the constant c estimated or not (``offset``): data detrended by their means (MATLAB's
``detrend``) keep the offset of an operating point that is not the means' (a record that does
not start at rest), which no structure without c fits exactly.

``fit`` is MATLAB's ``compare`` figure, 100 (1 - |y - yhat| / |y - mean(y)|) in percent.

Order selection compares information criteria, whose log(V) is meaningless once V is round-off:
on noise-free data every structure that contains the true one fits to about 1e-30 of the
output's variance, and which of them is smallest depends on the BLAS. So the loss is floored
at ``ROUND_OFF`` of the output's variance: every exact model then has one loss, and the
penalty alone picks the smallest structure.
"""

from dataclasses import dataclass
from itertools import product
from math import log

import numpy as np

from cosim.errors import UserError

ROUND_OFF = 1e-20  # a loss below this share of the output's variance is round-off: the data are exact
PENALTIES = {  # MATLAB's normalised forms (selstruc): the criterion is log(V) + penalty(d, N)
    "mdl": lambda parameters, samples: parameters * log(samples) / samples,  # Rissanen's: consistent
    "aic": lambda parameters, samples: 2 * parameters / samples,  # Akaike's: often a larger structure than the true
}


@dataclass
class Arx:
    na: int
    nb: int
    nk: int
    a: np.ndarray  # a_1 .. a_na
    b: np.ndarray  # b_1 .. b_nb
    sample_period: float
    loss: float  # mean squared one-step prediction error on the identification data
    output_variance: float  # of the identification data's outputs: what round-off is measured against
    offset: float | None = None  # c, where it was estimated

    @property
    def parameters(self) -> int:
        return self.na + self.nb + (self.offset is not None)

    @property
    def exact(self) -> bool:
        """The model reproduces its data to round-off: they look noise-free."""
        return self.loss <= ROUND_OFF * self.output_variance

    def criterion(self, name: str, samples: int) -> float:
        """``name``'s information criterion (``PENALTIES``), the loss floored at round-off."""
        floored = max(self.loss, ROUND_OFF * self.output_variance)
        return float(np.log(floored) + PENALTIES[name](self.parameters, samples))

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
        return -self.a @ past + self.b @ inputs + (self.offset or 0.0)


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


def estimate(u, y, na, nb, nk, sample_period, offset=False) -> Arx:
    """Least squares (eq. 41, solved by QR rather than the normal equations); with ``offset``,
    c too (a column of ones in Z)."""
    u, y = np.asarray(u, float), np.asarray(y, float)
    if na < 0 or nb < 1 or nk < 0:
        raise UserError(f"orders na={na}, nb={nb}, nk={nk}: need na >= 0, nb >= 1, nk >= 0")
    start = max(na, nk + nb - 1)
    if len(y) - start < 4 * (na + nb):
        raise UserError(f"{len(y)} samples are too few for na={na}, nb={nb}, nk={nk}: need at least "
                        f"{start + 4 * (na + nb)}")
    if np.ptp(u) == 0:
        raise UserError("the input is constant: it excites nothing; record with a varying input (PRBS)")
    if np.ptp(y) == 0:
        raise UserError("the output is constant: the input does not reach it; check the output column")
    Z, target = regressors(u, y, na, nb, nk)
    if offset:
        Z = np.column_stack([Z, np.ones(len(target))])
    theta, *_ = np.linalg.lstsq(Z, target, rcond=None)
    residual = target - Z @ theta
    return Arx(na, nb, nk, theta[:na], theta[na:na + nb], sample_period, float(np.mean(residual ** 2)),
               float(np.var(target)), float(theta[-1]) if offset else None)


def select(u, y, sample_period, criterion="mdl", offset=False, max_order=4, max_delay=3) -> Arx:
    """The orders with the smallest criterion on the data, as MATLAB's ``selstruc(arxstruc(...),
    criterion)``; of equal values the fewest parameters win, then the smallest delay, then na."""
    models = [estimate(u, y, na, nb, nk, sample_period, offset)
              for na, nb, nk in product(range(1, max_order + 1), range(1, max_order + 1), range(0, max_delay + 1))]
    return min(models, key=lambda m: (m.criterion(criterion, len(y)), m.parameters, m.nk, m.na))


def fit_percent(y, estimate_of_y) -> float:
    y, estimate_of_y = np.asarray(y, float), np.asarray(estimate_of_y, float)
    return float(100.0 * (1.0 - np.linalg.norm(y - estimate_of_y) / np.linalg.norm(y - y.mean())))
