"""State feedback u = -K x by LQR or pole placement, continuous and discrete (ZOH).

Conventions as in MATLAB and python-control: ``lqr(A, B, Q, R)``; the discrete gain is
``dlqr`` on the zero-order-hold model at the controller's sample period. With an input
delay (MATLAB's ``InputDelay``: the time from a sample to its command taking effect, as a
link to the robot adds) the discrete model carries the previous input as a state and the
gain acts on it too.
"""

from dataclasses import dataclass, replace
from typing import NamedTuple

import control
import numpy as np
import scipy.linalg

from cosim.errors import UserError


class DesignError(UserError):
    """A design is refused; ``argument`` names the argument of :func:`design` at fault
    (the command line puts its option's name there)."""

    def __init__(self, argument: str | None, reason: str, value=None):
        place = f"{argument} {value:g}" if value is not None else argument
        super().__init__(f"{place}: {reason}" if argument else reason)
        self.argument, self.reason, self.value = argument, reason, value


class Gains(NamedTuple):
    """A state feedback u = -K x in python-control's shape (``K, S, E = control.lqr(...)``):
    K (1 x n), S the Riccati solution (None for placement or a given gain), E the closed-loop poles."""

    K: np.ndarray
    S: np.ndarray | None
    E: np.ndarray


@dataclass
class Design:
    """A design: the continuous model and its gains, the ZOH model the discrete gains are
    designed on (with an input delay: the previous command its last state, ``u_previous``)."""

    system: control.StateSpace  # A, B of the control input, the model's state labels
    discrete_system: control.StateSpace  # its zero-order hold at the sample period (dt)
    continuous: Gains
    discrete: Gains
    method: str
    Q: np.ndarray | None = None  # the LQR weights, the same for both designs
    R: np.ndarray | None = None
    input_delay: float = 0.0
    blind_poles: np.ndarray | None = None  # the delay-free discrete gain's closed loop under the delay

    @property
    def sample_period(self) -> float:
        return float(self.discrete_system.dt)

    @property
    def controllability_rank(self) -> int:
        return int(np.linalg.matrix_rank(control.ctrb(self.system.A, self.system.B)))


def delayed_discretisation(A, B, sample_period: float, input_delay: float):
    """(Phi, Gamma_0, Gamma_1) of x[k+1] = Phi x[k] + Gamma_0 u[k] + Gamma_1 u[k-1]: the
    zero-order-hold model whose input u[k], computed from the sample x[k], takes effect
    ``input_delay`` after it (0 <= delay <= T; Astrom and Wittenmark, Computer-Controlled
    Systems, 2.3)."""
    n = A.shape[0]

    def hold(duration):  # exp(A t) and the integral of exp(A s) B over [0, t]
        block = np.zeros((n + 1, n + 1))
        block[:n, :n], block[:n, n:] = A, B
        exponential = scipy.linalg.expm(block * duration)
        return exponential[:n, :n], exponential[:n, n:]

    Phi, _ = hold(sample_period)
    after_delay, Gamma_0 = hold(sample_period - input_delay)
    _, during_delay = hold(input_delay)
    return Phi, Gamma_0, after_delay @ during_delay


def delayed_model(A, B, sample_period: float, input_delay: float):
    """The delayed ZOH model with the previous input as a state: z = [x; u[k-1]]."""
    Phi, Gamma_0, Gamma_1 = delayed_discretisation(A, B, sample_period, input_delay)
    n = A.shape[0]
    Az = np.block([[Phi, Gamma_1], [np.zeros((1, n + 1))]])
    return Az, np.vstack([Gamma_0, [[1.0]]])


def zoh_model(plant: control.StateSpace, sample_period: float, input_delay: float = 0.0) -> control.StateSpace:
    """The zero-order-hold model of ``plant`` (one input); with an ``input_delay`` the delayed
    model, its last state the previous command ``u_previous``."""
    if not input_delay:
        return control.c2d(plant, sample_period, "zoh")
    Az, Bz = delayed_model(np.asarray(plant.A), np.asarray(plant.B), sample_period, input_delay)
    return control.ss(Az, Bz, np.hstack([plant.C, np.zeros((plant.noutputs, 1))]), plant.D, sample_period,
                      states=[*plant.state_labels, "u_previous"], inputs=plant.input_labels,
                      outputs=plant.output_labels)


def design(system: control.StateSpace, *, Q=None, R=None, poles=None, gain=None,
           sample_period: float = 0.01, control_input: int = 0, input_delay: float = 0.0) -> Design:
    """Design state feedback for input ``control_input`` of ``system``.

    Give ``Q`` and ``R`` (LQR: ``control.lqr``, and ``control.dlqr`` on the ZOH model with
    the same Q and R), or ``poles`` (placement), or a given ``gain`` (the discrete gain then
    places the discrete poles at exp(p T) of the continuous closed loop). With an
    ``input_delay`` the discrete gain is designed on the delayed model (LQR: the previous
    input unweighted; placement: its extra pole at z = 0) and the delay-free gain's poles
    with the delay are reported beside it.
    """
    if not sample_period > 0:
        raise DesignError("sample_period", "the sample period must be positive", sample_period)
    plant = control.ss(system.A, np.asarray(system.B)[:, [control_input]], system.C,
                       np.asarray(system.D)[:, [control_input]], states=system.state_labels,
                       inputs=[system.input_labels[control_input]], outputs=system.output_labels)
    A, B, n = np.asarray(plant.A), np.asarray(plant.B), plant.nstates
    rank = int(np.linalg.matrix_rank(control.ctrb(A, B)))
    if rank < n:
        raise DesignError(None, f"the model is not controllable from its input (controllability rank {rank} "
                        f"of {n}): no state feedback can place all its poles")
    discrete_system = zoh_model(plant, sample_period)
    Ad, Bd = np.asarray(discrete_system.A), np.asarray(discrete_system.B)
    if gain is not None:
        K = _vector(gain, n, "gain")
        continuous = Gains(K, None, np.linalg.eigvals(A - B @ K))
        Kd, Sd = _place(Ad, Bd, np.exp(continuous.E * sample_period), "gain"), None
        method = "given gain"
    elif poles is not None:
        wanted = np.asarray(poles, dtype=complex)
        if wanted.size != n:
            raise DesignError("poles", f"give {n} poles for this {n}-state model, not {wanted.size}")
        K = _place(A, B, wanted, "poles")
        continuous = Gains(K, None, np.linalg.eigvals(A - B @ K))
        Kd, Sd = _place(Ad, Bd, np.exp(wanted * sample_period), "poles"), None
        method = "pole placement"
    else:
        Q = _weight(Q if Q is not None else np.eye(n), n, "Q", definite=False)
        R = _weight(R if R is not None else np.eye(1), 1, "R", definite=True)
        continuous = Gains(*control.lqr(A, B, Q, R))
        Kd, Sd, _ = control.dlqr(Ad, Bd, Q, R)
        method = "LQR"
    Kd = np.atleast_2d(Kd)
    weights = (Q, R) if method == "LQR" else (None, None)
    result = Design(plant, discrete_system, continuous, Gains(Kd, Sd, np.linalg.eigvals(Ad - Bd @ Kd)), method,
                    *weights)
    return _with_delay(result, poles, gain, input_delay) if input_delay else result


def _with_delay(result: Design, poles, gain, input_delay: float) -> Design:
    """The discrete design redone on the model with the input delay."""
    T = result.sample_period
    if not 0.0 <= input_delay <= T:
        raise DesignError("input_delay", f"the delay must be between 0 and the sample period {T:g} s; use a "
                                         f"longer sample period", input_delay)
    if gain is not None:
        raise DesignError("input_delay", "give LQR weights or poles; a given gain is not redesigned", input_delay)
    delayed = zoh_model(result.system, T, input_delay)
    Az, Bz = np.asarray(delayed.A), np.asarray(delayed.B)
    if poles is not None:
        Kz, Sz = _place(Az, Bz, np.append(np.exp(np.asarray(poles, dtype=complex) * T), 0.0), "poles"), None
    else:
        Kz, Sz, _ = control.dlqr(Az, Bz, scipy.linalg.block_diag(result.Q, 0.0), result.R)
    Kz = np.atleast_2d(Kz)
    blind = np.hstack([result.discrete.K, [[0.0]]])
    return replace(result, discrete_system=delayed, discrete=Gains(Kz, Sz, np.linalg.eigvals(Az - Bz @ Kz)),
                   input_delay=input_delay, blind_poles=np.linalg.eigvals(Az - Bz @ blind))


def _vector(values, n, option):
    vector = np.atleast_2d(np.asarray(values, dtype=float))
    if vector.size != n:
        raise DesignError(option, f"give {n} gains for this {n}-state model, not {vector.size}")
    return vector.reshape(1, n)


def _weight(matrix, n, option, definite):
    matrix = np.asarray(matrix, dtype=float)
    if matrix.ndim <= 1:  # diagonal values
        matrix = np.diag(np.atleast_1d(matrix))
    if matrix.shape != (n, n):
        raise DesignError(option, f"the weight must be {n}x{n} (or {n} diagonal values), not "
                                  f"{matrix.shape[0]}x{matrix.shape[1]}")
    if not np.allclose(matrix, matrix.T):
        raise DesignError(option, "the weight must be symmetric")
    smallest = float(np.min(np.linalg.eigvalsh(matrix)))
    if definite and smallest <= 0:
        raise DesignError(option, f"the weight must be positive definite (smallest eigenvalue {smallest:g})")
    if not definite and smallest < -1e-12:
        raise DesignError(option, f"the weight must be positive semidefinite (smallest eigenvalue "
                                  f"{smallest:g})")
    return matrix


def _place(A, B, poles, argument):
    try:
        return np.atleast_2d(control.place(A, B, poles))
    except (ValueError, np.linalg.LinAlgError) as error:
        raise DesignError(argument, f"the poles cannot be placed: {error}") from None


def design_planar(system: control.StateSpace, lean_per_alpha: float, **options) -> Design:
    """The planar model (eq. 34): the steering angle is driven by the steering, not by the
    wheel torque, so it cannot be controlled. The gain on [omega_B, phi_B, omega_W] is
    designed on that controllable part; the gain on alpha makes the robot lean into a
    steady turn (phi = lean_per_alpha alpha, from g phi = (v^2/a) alpha) with the wheel at
    rest, instead of fighting the turn with the wheel."""
    labels = system.state_labels
    part = design(control.ss(system.A[:3, :3], system.B[:3, :1], system.C[:, :3], system.D[:, :1],
                             states=labels[:3], inputs=system.input_labels[:1], outputs=system.output_labels),
                  **options)
    plant = control.ss(system.A, system.B[:, :1], system.C, system.D[:, :1], states=labels,
                       inputs=system.input_labels[:1], outputs=system.output_labels)
    discrete_system = zoh_model(plant, part.sample_period, part.input_delay)

    def with_alpha(K):  # [K_x, K_alpha, K_u_previous if any]
        return np.hstack([K[:, :3], [[-K[0, 1] * lean_per_alpha]], K[:, 3:]])

    K, Kd = with_alpha(part.continuous.K), with_alpha(part.discrete.K)
    continuous = Gains(K, None, np.linalg.eigvals(plant.A - plant.B @ K))
    discrete = Gains(Kd, None, np.linalg.eigvals(discrete_system.A - discrete_system.B @ Kd))
    blind = None if part.blind_poles is None else np.append(part.blind_poles, 1.0)  # alpha's mode, z = 1
    return replace(part, system=plant, discrete_system=discrete_system, continuous=continuous, discrete=discrete,
                   method=part.method + " on the controllable part", blind_poles=blind)
