"""State feedback u = -K x by LQR or pole placement, continuous and discrete (ZOH).

Conventions as in MATLAB and python-control: ``lqr(A, B, Q, R)``; the discrete gain is
``dlqr`` on the zero-order-hold model at the controller's sample period. With an input
delay (MATLAB's ``InputDelay``: the time from a sample to its command taking effect, as a
link to the robot adds) the discrete model carries the previous input as a state and the
gain acts on it too.
"""

from dataclasses import dataclass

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


@dataclass
class Design:
    """The result of a design, as ``singletrack design --json`` prints it."""

    A: np.ndarray
    B: np.ndarray
    open_loop_poles: np.ndarray
    controllability_rank: int
    K: np.ndarray
    K_discrete: np.ndarray
    sample_period: float
    closed_loop_poles: np.ndarray
    closed_loop_poles_discrete: np.ndarray
    method: str
    input_delay: float = 0.0
    K_u_previous: float = 0.0  # gain on the previous input (u = -K_discrete x - K_u_previous u_previous)
    blind_poles_discrete: np.ndarray | None = None  # the delay-free gain's closed loop with the delay

    def as_json(self) -> dict:
        return {"A": self.A.tolist(), "B": self.B.tolist(),
                "open_loop_poles": _complex_list(self.open_loop_poles),
                "controllability_rank": self.controllability_rank,
                "K": self.K.ravel().tolist(), "K_discrete": self.K_discrete.ravel().tolist(),
                "sample_period": self.sample_period,
                "closed_loop_poles": _complex_list(self.closed_loop_poles),
                "closed_loop_poles_discrete": _complex_list(self.closed_loop_poles_discrete),
                "method": self.method, "input_delay": self.input_delay, "K_u_previous": self.K_u_previous,
                "blind_poles_discrete": None if self.blind_poles_discrete is None
                else _complex_list(self.blind_poles_discrete)}


def _complex_list(values):
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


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


def design(system: control.StateSpace, *, Q=None, R=None, poles=None, gain=None,
           sample_period: float = 0.01, control_input: int = 0, input_delay: float = 0.0) -> Design:
    """Design state feedback for input ``control_input`` of ``system``.

    Give ``Q`` and ``R`` (LQR), or ``poles`` (placement), or a given ``gain`` (the discrete
    gain then places the discrete poles at exp(p T) of the continuous closed loop). With an
    ``input_delay`` the discrete gain is designed on the delayed model (LQR: the previous
    input unweighted; placement: its extra pole at z = 0) and the delay-free gain's poles
    with the delay are reported beside it.
    """
    A = np.asarray(system.A, dtype=float)
    B = np.asarray(system.B, dtype=float)[:, [control_input]]
    n = A.shape[0]
    if not sample_period > 0:
        raise DesignError("sample_period", "the sample period must be positive", sample_period)
    rank = int(np.linalg.matrix_rank(control.ctrb(A, B)))
    if rank < n:
        raise DesignError(None, f"the model is not controllable from its input (controllability rank {rank} "
                        f"of {n}): no state feedback can place all its poles")
    discrete = control.c2d(control.ss(A, B, np.eye(n), np.zeros((n, 1))), sample_period, "zoh")
    Ad, Bd = np.asarray(discrete.A), np.asarray(discrete.B)
    if gain is not None:
        K = _vector(gain, n, "gain")
        method = "given gain"
        Kd = _place(Ad, Bd, np.exp(np.linalg.eigvals(A - B @ K) * sample_period), "gain")
    elif poles is not None:
        wanted = np.asarray(poles, dtype=complex)
        if wanted.size != n:
            raise DesignError("poles", f"give {n} poles for this {n}-state model, not {wanted.size}")
        K = _place(A, B, wanted, "poles")
        Kd = _place(Ad, Bd, np.exp(wanted * sample_period), "poles")
        method = "pole placement"
    else:
        Q = _weight(Q if Q is not None else np.eye(n), n, "Q", definite=False)
        R = _weight(R if R is not None else np.eye(1), 1, "R", definite=True)
        K, _, _ = control.lqr(A, B, Q, R)
        Kd, _, _ = control.dlqr(Ad, Bd, Q, R)
        method = "LQR"
    K, Kd = np.atleast_2d(K), np.atleast_2d(Kd)
    result = Design(A, B, np.linalg.eigvals(A), rank, K, Kd, sample_period,
                    np.linalg.eigvals(A - B @ K), np.linalg.eigvals(Ad - Bd @ Kd), method)
    return _with_delay(result, Q, R, poles, gain, input_delay) if input_delay else result


def _with_delay(result: Design, Q, R, poles, gain, input_delay: float) -> Design:
    """The design redone on the model with the input delay."""
    T, n = result.sample_period, result.A.shape[0]
    if not 0.0 <= input_delay <= T:
        raise DesignError("input_delay", f"the delay must be between 0 and the sample period {T:g} s; use a "
                                         f"longer sample period", input_delay)
    if gain is not None:
        raise DesignError("input_delay", "give LQR weights or poles; a given gain is not redesigned", input_delay)
    Az, Bz = delayed_model(result.A, result.B, T, input_delay)
    if poles is not None:
        wanted = np.append(np.exp(np.asarray(poles, dtype=complex) * T), 0.0)
        Kz = _place(Az, Bz, wanted, "poles")
    else:
        Kz, _, _ = control.dlqr(Az, Bz, scipy.linalg.block_diag(Q, 0.0), R)
    Kz = np.atleast_2d(Kz)
    blind = np.hstack([result.K_discrete, [[0.0]]])
    result.K_discrete, result.K_u_previous, result.input_delay = Kz[:, :n], float(Kz[0, n]), input_delay
    result.closed_loop_poles_discrete = np.linalg.eigvals(Az - Bz @ Kz)
    result.blind_poles_discrete = np.linalg.eigvals(Az - Bz @ blind)
    return result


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
    A = np.asarray(system.A, dtype=float)
    B = np.asarray(system.B, dtype=float)
    part = design(control.ss(A[:3, :3], B[:3, :1], np.eye(3), np.zeros((3, 1))), **options)
    K_alpha = -part.K[0, 1] * lean_per_alpha
    K_alpha_d = -part.K_discrete[0, 1] * lean_per_alpha
    K = np.append(part.K, K_alpha).reshape(1, 4)
    Kd = np.append(part.K_discrete, K_alpha_d).reshape(1, 4)
    rank = int(np.linalg.matrix_rank(control.ctrb(A, B[:, :1])))
    closed = np.linalg.eigvals(A - B[:, :1] @ K)
    return Design(A, B[:, :1], np.linalg.eigvals(A), rank, K, Kd, part.sample_period, closed,
                  part.closed_loop_poles_discrete, part.method + " on the controllable part",
                  part.input_delay, part.K_u_previous, part.blind_poles_discrete)
