"""What a model's errors say about it, as MATLAB's ``resid`` shows it: the residuals'
autocorrelation (white if the model took everything the data hold) and their
cross-correlation with the input (zero if nothing of the input is left unexplained), each
normalised to 1 at lag 0 and drawn against the 99 % band of a white residual independent
of the input, +-2.58 / sqrt(N). And the figures of an identification: the residual
analysis and a Bode plot of the identified model against the physical one."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.plotting import plt

LAGS = 25  # MATLAB's resid default
BAND = 2.5758  # the normal distribution's 99.5 % point: a 99 % band either side


@dataclass
class Whiteness:
    lags: np.ndarray  # 0 .. LAGS
    autocorrelation: np.ndarray
    cross_lags: np.ndarray  # -LAGS .. LAGS: positive, the input leads the residual
    cross_correlation: np.ndarray
    band: float

    def outside(self) -> dict:
        """The shares of the lags outside the band (the autocorrelation's lag 0, 1 by
        definition, left out): near 1 % for a white residual independent of the input."""
        return {"autocorrelation": float(np.mean(np.abs(self.autocorrelation[1:]) > self.band)),
                "cross_correlation": float(np.mean(np.abs(self.cross_correlation) > self.band))}


def whiteness(residual, inputs, lags: int = LAGS) -> Whiteness:
    """The correlations of ``residual`` (mean removed) with itself and with ``inputs``."""
    e = np.asarray(residual, float) - np.mean(residual)
    u = np.asarray(inputs, float) - np.mean(inputs)
    n = e.size
    lags = min(lags, n - 1)
    auto = np.array([e[k:] @ e[:n - k] for k in range(lags + 1)]) / (e @ e)
    shifts = np.arange(-lags, lags + 1)
    cross = np.array([e[k:] @ u[:n - k] if k >= 0 else e[:n + k] @ u[-k:] for k in shifts]) \
        / np.sqrt((e @ e) * (u @ u))
    return Whiteness(np.arange(lags + 1), auto, shifts, cross, BAND / np.sqrt(n))


def whiteness_figure(analyses: dict, input_name: str, path: Path, title: str):
    """Autocorrelation and cross-correlation panels, one row for each of ``analyses``
    ({signal: Whiteness}), the 99 % band shaded."""
    fig, axes = plt.subplots(len(analyses), 2, squeeze=False, figsize=(9, 1.4 + 2.3 * len(analyses)))
    for row, (name, analysis) in zip(axes, analyses.items()):
        for axis, lags, values, what in ((row[0], analysis.lags, analysis.autocorrelation,
                                          f"autocorrelation of the {name} residual"),
                                         (row[1], analysis.cross_lags, analysis.cross_correlation,
                                          f"cross-correlation, {name} residual and {input_name}")):
            axis.axhspan(-analysis.band, analysis.band, color="tab:blue", alpha=0.15, label="99 % band")
            axis.vlines(lags, 0, values, color="black", linewidth=1.2)
            axis.plot(lags, values, "o", color="black", markersize=2.5)
            axis.axhline(0, color="grey", linewidth=0.6)
            axis.set_title(what, fontsize=9)
            axis.set_xlabel("lag [samples]", fontsize=8)
            axis.grid(True, alpha=0.3)
        row[0].legend(fontsize=8, loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def bode_figure(omega, responses: dict, path: Path, title: str, unit: str):
    """Magnitude and phase of ``responses`` ({label: complex values at omega, rad/s})."""
    fig, (magnitude, phase) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for (label, values), style in zip(responses.items(), ("-", "--", ":")):
        magnitude.semilogx(omega, 20 * np.log10(np.abs(values)), style, label=label)
        phase.semilogx(omega, np.degrees(np.unwrap(np.angle(values))), style, label=label)
    magnitude.set_ylabel(f"magnitude [dB re 1 {unit}]")
    phase.set_ylabel("phase [deg]")
    phase.set_xlabel("frequency [rad/s]")
    for axis in (magnitude, phase):
        axis.grid(True, which="both", alpha=0.3)
    magnitude.legend(fontsize=8, loc="lower left")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
