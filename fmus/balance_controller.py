"""Balance controller: what the NXT brick (or the PC driving it) runs, as an FMU.

It reads only what the real robot gives: the gyro's raw counts and the wheel motor's
tacho count. Every ``sample_period`` it

1. calibrates: for ``calibration_time`` after the start (robot held still) it averages the
   gyro counts into the offset and commands 0 V (the thesis's 5 s calibration), all but the
   sample at the start (a host may not have passed it the sensors' values yet: fmpy's
   simulate_ssp hands every input 0 in the first step); if their
   spread (standard deviation) exceeds ``calibration_max_spread`` the robot moved, and the
   controller refuses to go on (an error, 0 V);
2. estimates x = [omega_B, phi_B, omega_W], with ``estimator`` high_pass, the thesis's: the
   rate is counts minus a slowly tracked offset (a high-pass filter, time constant
   ``hp_time_constant``), the lean its integral, the wheel speed from tacho differences;
   or kalman, a Kalman filter on eq. 19 with the encoder angle, a gyro-bias state, whose
   bias the dynamics make observable (docs/thesis-errata.md, "The robot fell over from gyro drift"),
   and an external lean-torque state (a push), so that a push is not read as bias: a torque
   moves the body against the wheel, which the encoder sees, a bias does not;
3. applies u = -K x - K_u_previous u_previous (the second term from a design with the
   ``input_delay`` a link adds between the sample and the motors: ``singletrack design
   --input-delay``; the Kalman filter predicts with the same delay, or with each cycle's own
   timing when a hardware adapter's measured ``sample_interval`` and ``command_delay`` are
   connected), limits the torque to
   +-tau_max and turns it into a voltage through the motor model (``fmus/nxt_motor.py``):
   ``voltage_law`` back_emf, the motor inverted, U = c3 t^3 + (R / k_t) t + k_e omega_rel with
   t = tau / n; measured, the stall curve alone (eq. 43); motor_in_design, the motors in the
   design (``singletrack design reaction-wheel-motor``): u is the stall torque v, the torque
   v - n k_t k_e omega_rel / R its linear model's, so U is the stall curve's voltage for v, for
   loops too slow to compensate the back-EMF once a period (the wheel's speed changes within
   it); +-U_max;
4. stops the motors (0 V, ``fallen``) once |phi_B estimate| exceeds ``fall_limit``, or once
   the torque demand has stayed beyond tau_max for ``saturation_time_limit``: a robot that
   fell while its gyro was past its range (360 deg/s) lies on the ground with a lean
   estimate short of the limit, its motors stalled at full voltage.

The outputs are computed at the sampling instant from the inputs then present (they are
a direct feedthrough of the sensor readings) and held until the next one.
"""

import math
from typing import NamedTuple

from pythonfmu import Boolean, Fmi2Variability
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from .nxt_motor import (BACK_EMF, MEASURED, MOTOR_IN_DESIGN, VOLTAGE_LAW, declare_motor_inversion, motor_torque, motor_voltage,
                        stall_torque)
from .plumbing import Selector, SingletrackSlave
from .robot import BODY, ENCODER_COUNTS, G, GYRO, STALL_TORQUE, WHEEL_MOTORS

ESTIMATOR = Selector("Estimator", "how the controller estimates the lean states from the gyro and the tacho", (
    ("high_pass", "the thesis's: a slowly tracked gyro offset (high-pass), the lean its integral"),
    ("kalman", "a Kalman filter on eq. 19 with a gyro-bias and a lean-torque disturbance state"),
))
HIGH_PASS, KALMAN = range(len(ESTIMATOR.items))


class BalanceController(SingletrackSlave):
    """Discrete LQR balance controller with gyro calibration and drift estimation."""

    description = "Discrete balance controller: gyro and encoder counts in, motor voltage out"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)
    internal_state = ("_samples", "_time", "_calibration_sum", "_calibration_squares", "_calibration_count",
                      "_offset", "_tracked_offset", "_previous_count", "_x", "_torque", "_torque_before",
                      "_outputs", "_gain", "_saturated_since")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("sample_period", 0.01, "s", "controller sample period", above=0.0)
        self.parameter("K_omega_B", -0.30842, "N.m.s/rad", "feedback gain on the lean rate "
                       "(u = -K x; default: the thesis's gain, eq. 52)")
        self.parameter("K_phi_B", -4.32037, "N.m/rad", "feedback gain on the lean")
        self.parameter("K_omega_W", -4.2e-5, "N.m.s/rad", "feedback gain on the wheel speed")
        self.parameter("K_u_previous", 0.0, "1", "feedback gain on the previous torque command "
                       "(a delay-aware design)")
        self.parameter("input_delay", 0.0, "s", "time from a sample to its command acting on the motors "
                       "(at most sample_period; the Kalman filter's prediction)", minimum=0.0)
        self.selector_parameter("estimator", ESTIMATOR, HIGH_PASS, "how the lean states are estimated")
        self.parameter("calibration_time", 5.0, "s", "gyro calibration at rest after the start",
                       minimum=0.0)
        self.parameter("gyro_offset", GYRO["offset"], "1", "gyro offset in counts, used when "
                       "calibration_time is 0", minimum=0.0)
        self.parameter("calibration_max_spread", 5.0, "1", "largest standard deviation of the gyro "
                       "counts during calibration (a robot held still: about 1)", above=0.0)
        self.parameter("phi_B_initial", 0.0, "rad", "lean at the end of calibration (the stand's angle)")
        self.parameter("gyro_sensitivity", GYRO["sensitivity"], "s/rad", "gyro counts per rad/s", above=0.0)
        self.integer_parameter("counts_per_revolution", ENCODER_COUNTS, "encoder counts per wheel revolution",
                               minimum=1)
        self.parameter("hp_time_constant", 20.0, "s", "time constant of the offset tracking "
                       "(estimator high_pass)", above=0.0)
        self.parameter("gyro_noise", GYRO["noise_std"], "1", "gyro noise, counts (Kalman measurement noise)", above=0.0)
        self.parameter("bias_random_walk", 1.0, "1", "gyro offset random walk, counts per "
                       "square root of a second (Kalman)", above=0.0)
        self.parameter("torque_noise", 0.02, "N.m", "unmodelled lean torque (Kalman process "
                       "noise)", above=0.0)
        self.parameter("disturbance_torque", 0.3, "N.m", "typical external lean torque, a push: the "
                       "standard deviation of the Kalman filter's disturbance state", above=0.0)
        self.parameter("disturbance_time", 0.2, "s", "how long an external lean torque typically lasts: "
                       "the time constant of the Kalman filter's disturbance state", above=0.0)
        self.parameter("J_B", BODY["J_B"], "kg.m2", "body inertia of the model (Table 4)", above=0.0)
        self.parameter("J_W", BODY["J_W"], "kg.m2", "wheel inertia of the model (Table 4)", above=0.0)
        self.parameter("mass_moment", (BODY["m_B"] + BODY["m_W"]) * BODY["l_1"], "kg.m", "m_B l_1 + m_W l of the model", above=0.0)
        self.parameter("g", G, "m/s2", "gravitational acceleration", above=0.0)
        self.parameter("k_B", BODY["k_B"], "N.m.s/rad", "body friction of the model", minimum=0.0)
        self.parameter("k_W", BODY["k_W"], "N.m.s/rad", "wheel friction of the model", minimum=0.0)
        self.parameter("tau_max", WHEEL_MOTORS * STALL_TORQUE, "N.m",
                       f"torque limit ({WHEEL_MOTORS} NXT motors, {STALL_TORQUE} N m each)", above=0.0)
        self.selector_parameter("voltage_law", VOLTAGE_LAW, BACK_EMF, "how the torque command becomes the "
                                "motor voltage", offered=(MEASURED, BACK_EMF, MOTOR_IN_DESIGN))
        self.integer_parameter("n_motors", 2, "motors driving the wheel", minimum=1)
        declare_motor_inversion(self)
        self.parameter("fall_limit", 0.6, "rad", "estimated lean beyond which the motors stop", above=0.0)
        self.parameter("saturation_time_limit", 1.0, "s", "the motors stop when the torque demand stays "
                       "beyond tau_max this long (a fall the lean estimate misses)", above=0.0)
        self.integer_input("gyro_counts", round(GYRO["offset"]), "raw gyro reading, counts")
        self.integer_input("encoder_count", 0, "wheel motor tacho count")
        self.input("sample_interval", 0.0, "s", "time since the previous sample, as a hardware adapter "
                   "measures it (0: sample_period)")
        self.input("command_delay", 0.0, "s", "delay the last command had, as a hardware adapter measures "
                   "it (0: input_delay)")
        estimate = dict(depends_on=("gyro_counts", "encoder_count", "sample_interval", "command_delay"),
                        variability=Fmi2Variability.discrete)
        self.output("U", "V", "motor voltage command", getter=lambda: self._output(0), **estimate)
        self.output("tau_cmd", "N.m", "wheel torque command after the limits (voltage_law "
                    "motor_in_design: the stall torque the voltage gives)",
                    getter=lambda: self._output(1), **estimate)
        self.output("omega_B_hat", "rad/s", "estimated lean rate", getter=lambda: self._output(2), **estimate)
        self.output("phi_B_hat", "rad", "estimated lean", getter=lambda: self._output(3), **estimate)
        self.output("omega_W_hat", "rad/s", "estimated wheel speed", getter=lambda: self._output(4), **estimate)
        self.output("bias_hat", "rad/s", "estimated gyro bias (Kalman) or offset change (high-pass)",
                    getter=lambda: self._output(5), **estimate)
        self.output("disturbance_hat", "N.m", "estimated external lean torque (Kalman; high-pass: 0)",
                    getter=lambda: self._output(8), **estimate)
        self.output("calibrating", None, "true while calibrating", kind=Boolean,
                    getter=lambda: self._output(6), **estimate)
        self.output("fallen", None, "true once the motors were stopped for a fall", kind=Boolean,
                    getter=lambda: self._output(7), **estimate)
        self._samples = 0  # samples taken
        self._time = 0.0  # time since the start
        self._calibration_sum, self._calibration_squares, self._calibration_count = 0.0, 0.0, 0
        self._offset = GYRO["offset"]  # gyro offset from the calibration, counts
        self._tracked_offset = None  # the high-pass estimator's slowly tracked offset
        self._previous_count = None
        self._x = [0.0] * 6  # omega_B, phi_B, omega_W, phi_rel, bias, disturbance
        self._torque = 0.0  # torque commanded at the last sample: acts input_delay after it
        self._torque_before = 0.0  # the one before, acting until then
        self._outputs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, True, False, 0.0]
        self._gain = None  # the steady-state Kalman filter (KalmanFilter), made at initialisation
        self._saturated_since = None  # time since which the torque demand is beyond tau_max

    def initialize(self):
        if self.input_delay > self.sample_period:
            self._broken = (f"input_delay {self.input_delay:g} s exceeds sample_period {self.sample_period:g} s; "
                            f"use a longer sample period")
            self.log(self._broken, Fmi2Status.error)
        self._offset = self.gyro_offset
        self._x = [0.0, self.phi_B_initial, 0.0, 0.0, 0.0, 0.0]
        if self.estimator == KALMAN:
            self._gain = kalman_model(self)
        if self.calibration_time <= 0.0:
            self._outputs[6] = False

    def advance(self, time, step):
        self._sample_if_due()
        self._time += step

    def _check_stillness(self):
        """Refuse to balance on an offset taken while the robot moved."""
        spread = math.sqrt(max(self._calibration_squares / self._calibration_count - self._offset ** 2, 0.0))
        if spread > self.calibration_max_spread:
            self._broken = (f"the robot moved during the gyro calibration (spread {spread:.1f} counts > "
                            f"calibration_max_spread {self.calibration_max_spread:g}); hold it still and restart")
            self.log(self._broken, Fmi2Status.error)

    def _output(self, index):
        self._sample_if_due()
        return self._outputs[index]

    def _sample_if_due(self):
        """Take the sample of the present instant, once, from the inputs now present."""
        if self._samples * self.sample_period > self._time + 1e-9 * self.sample_period:
            return
        self._samples += 1
        counts, tacho = float(self.gyro_counts), int(self.encoder_count)
        if self._time < self.calibration_time - 1e-9:
            if self._samples > 1:  # not the sample at the start (see the module's docstring)
                self._calibration_sum += counts
                self._calibration_squares += counts * counts
                self._calibration_count += 1
                self._offset = self._calibration_sum / self._calibration_count
            if self._time + self.sample_period >= self.calibration_time - 1e-9 and self._calibration_count:  # the last
                self._check_stillness()
            self._previous_count = tacho
            self._outputs = [0.0, 0.0, 0.0, self.phi_B_initial, 0.0, 0.0, True, False, 0.0]
            return
        if self._outputs[7]:  # fallen: the motors stay stopped
            return
        relative_angle = tacho * 2.0 * math.pi / self.counts_per_revolution
        if self.estimator == KALMAN:
            omega_B, phi_B, omega_W, bias, disturbance = self._kalman(counts, relative_angle)
        else:
            (omega_B, phi_B, omega_W, bias), disturbance = self._high_pass(counts, tacho), 0.0
        self._previous_count = tacho
        demand = -(self.K_omega_B * omega_B + self.K_phi_B * phi_B + self.K_omega_W * omega_W
                   + self.K_u_previous * self._torque)
        voltage, applied = self._voltage(demand, omega_W - omega_B)
        if applied != demand:
            self._saturated_since = self._time if self._saturated_since is None else self._saturated_since
        else:
            self._saturated_since = None
        stuck = self._saturated_since is not None and \
            self._time - self._saturated_since >= self.saturation_time_limit - 1e-9
        fallen = abs(phi_B) > self.fall_limit or stuck
        if fallen:
            voltage, applied = 0.0, 0.0
        self._torque_before, self._torque = self._torque, applied
        self._outputs = [voltage, applied, omega_B, phi_B, omega_W, bias, False, fallen, disturbance]

    def _high_pass(self, counts, tacho):
        """The thesis's estimator: offset tracked slowly, lean integrated, wheel speed differenced."""
        period = self.sample_interval if self.sample_interval > 0.0 else self.sample_period
        tracked = self._offset if self._tracked_offset is None else self._tracked_offset
        self._tracked_offset = tracked + period / self.hp_time_constant * (counts - tracked)
        omega_B = (counts - self._tracked_offset) / self.gyro_sensitivity
        self._x[1] += omega_B * period
        previous = tacho if self._previous_count is None else self._previous_count
        omega_rel = (tacho - previous) * 2.0 * math.pi / self.counts_per_revolution / period
        bias = (self._tracked_offset - self._offset) / self.gyro_sensitivity
        return omega_B, self._x[1], omega_rel + omega_B, bias

    def _kalman(self, counts, relative_angle):
        """One predict-correct step of the steady-state Kalman filter, its prediction over the
        cycle's measured interval and delay when an adapter gives them."""
        hold, M = self._gain.hold, self._gain.M
        if self.sample_interval > 0.0:
            delay = self.command_delay if self.command_delay > 0.0 else self.input_delay
            hold = delayed_hold(self._gain.A, self._gain.B, self.sample_interval, min(delay, self.sample_interval))
        Ad, B_now, B_before = hold
        x = [sum(a * v for a, v in zip(row, self._x)) + b * self._torque + c * self._torque_before
             for row, b, c in zip(Ad, B_now, B_before)]
        measured = ((counts - self._offset) / self.gyro_sensitivity, relative_angle)
        innovation = (measured[0] - (x[0] + x[4]), measured[1] - x[3])
        self._x = [v + m0 * innovation[0] + m1 * innovation[1] for v, (m0, m1) in zip(x, M)]
        return self._x[0], self._x[1], self._x[2], self._x[4], self._x[5]

    def _voltage(self, demand, omega_rel):
        """(voltage, input it gives) for the law's demand: the torque within +-tau_max through
        the motor model, or (voltage_law motor_in_design) the stall torque within +-tau_max of
        the back-EMF's and within what U_max gives; the voltage within +-U_max."""
        if self.voltage_law == MOTOR_IN_DESIGN:
            back_emf = motor_damping(self) * omega_rel  # the torque the back-EMF takes, N m
            stall_limit = self.n_motors * stall_torque(self.U_max, self.c3, self.R / self.k_t)
            stall = min(max(demand, back_emf - self.tau_max), back_emf + self.tau_max)
            stall = min(max(stall, -stall_limit), stall_limit)
            return motor_voltage(self, stall / self.n_motors, 0.0, back_emf=False), stall
        torque = min(max(demand, -self.tau_max), self.tau_max)
        compensated = self.voltage_law == BACK_EMF
        voltage = motor_voltage(self, torque / self.n_motors, omega_rel, compensated)
        limited = min(max(voltage, -self.U_max), self.U_max)
        if limited == voltage:
            return voltage, torque
        return limited, self.n_motors * motor_torque(self, limited, omega_rel if compensated else 0.0)


def motor_damping(p):
    """n k_t k_e / R: the torque per rad/s of relative wheel speed the motors' back-EMF takes."""
    return p.n_motors * p.k_t * p.k_e / p.R


class KalmanFilter(NamedTuple):
    """The BalanceController's steady-state Kalman filter: x' = A x + B u (continuous, the
    states omega_B, phi_B, omega_W, the encoder angle phi_rel, the gyro bias and the external
    lean torque), its hold (Ad, B_now, B_before) over the sample period with the input delay, the measurements
    y = C x (gyro rate, encoder angle), the noise covariances Q (per period) and R, the
    predicted covariance P and the gain M of the correction x = x_predicted + M (y - C x_predicted)
    (MATLAB's dlqe's M; python-control's dlqe gives Ad M)."""

    A: list
    B: list
    hold: tuple
    C: list
    Q: list
    R: list
    P: list
    M: list


def kalman_model(p) -> KalmanFilter:
    """The Kalman filter of a BalanceController's parameters ``p`` (the FMU, or anything with
    its parameters as attributes: ``singletrack design`` reports it): eq. 19 (with the motors'
    back-EMF for motor_in_design) with the encoder angle, a bias state (a random walk) and a
    lean-torque state, and the gain by the Riccati recursion to its fixed point.

    The lean torque decays with ``disturbance_time`` (a first-order Gauss-Markov process of
    standard deviation ``disturbance_torque``), not a random walk: a lasting torque d and a
    lean offset -d / (g mass_moment) look the same to a gyro and an encoder (an unobservable mode at
    z = 1, no steady-state filter); a push that ends is told from a lean."""
    T = p.sample_period
    moment = p.mass_moment
    c = motor_damping(p) if p.voltage_law == MOTOR_IN_DESIGN else 0.0  # the input is then the stall torque
    A = [[-(p.k_B + p.k_W + c) / p.J_B, p.g * moment / p.J_B, (p.k_W + c) / p.J_B, 0.0, 0.0, 1.0 / p.J_B],
         [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
         [(p.k_W + c) / p.J_W, 0.0, -(p.k_W + c) / p.J_W, 0.0, 0.0, 0.0],
         [-1.0, 0.0, 1.0, 0.0, 0.0, 0.0],
         [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
         [0.0, 0.0, 0.0, 0.0, 0.0, -1.0 / p.disturbance_time]]
    B = [-1.0 / p.J_B, 0.0, 1.0 / p.J_W, 0.0, 0.0, 0.0]
    hold = delayed_hold(A, B, T, p.input_delay)
    Ad = hold[0]
    C = [[1.0, 0.0, 0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]]
    torque_rate = (p.torque_noise / p.J_B) ** 2 * T
    bias_walk = (p.bias_random_walk / p.gyro_sensitivity) ** 2 * T
    disturbance_rate = 2.0 * p.disturbance_torque ** 2 / p.disturbance_time * T  # its stationary variance: disturbance_torque^2
    Q = _diagonal([torque_rate, 1e-12, (p.torque_noise / p.J_W) ** 2 * T, 1e-12, bias_walk, disturbance_rate])
    R = _diagonal([(p.gyro_noise / p.gyro_sensitivity) ** 2,
                   (2.0 * math.pi / p.counts_per_revolution) ** 2 / 12.0])
    P = _diagonal([1.0] * len(A))
    for _ in range(5000):  # the Riccati recursion to its fixed point
        predicted = _add(_mul(_mul(Ad, P), _transpose(Ad)), Q)
        S = _add(_mul(_mul(C, predicted), _transpose(C)), R)
        M = _mul(_mul(predicted, _transpose(C)), _inverse2(S))
        updated = _sub(predicted, _mul(_mul(M, C), predicted))
        change = max(abs(a - b) for ra, rb in zip(updated, P) for a, b in zip(ra, rb))
        P = updated
        if change < 1e-16:
            break
    return KalmanFilter(A, B, hold, C, Q, R, predicted, M)


def delayed_hold(A, B, period, delay):
    """(Ad, B_now, B_before) of x+ = Ad x + B_now u + B_before u_before over ``period``: the
    last command u acts for its last period - delay, the one before for its first delay."""
    after_delay, B_now = _discretise(A, B, period - delay)
    over_delay, during_delay = _discretise(A, B, delay)
    return (_mul(after_delay, over_delay), B_now,  # exp(A T) = exp(A (T - delay)) exp(A delay)
            [sum(a * b for a, b in zip(row, during_delay)) for row in after_delay])


def _discretise(A, B, T, terms=20):
    """exp(A T) and its integral times B: the Taylor series on T / 2^s with |A| T / 2^s below
    1/2, then doubled s times (exp(2h) = exp(h)^2, integral(2h) = integral(h) + exp(h) integral(h))."""
    n = len(A)
    norm = max(sum(abs(v) for v in row) for row in A) * T
    halvings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    h = T / 2 ** halvings
    Ad = _diagonal([1.0] * n)
    integral = _diagonal([h] * n)
    term = _diagonal([1.0] * n)
    for k in range(1, terms):
        term = [[v * h / k for v in row] for row in _mul(term, A)]
        Ad = _add(Ad, term)
        integral = _add(integral, [[v * h / (k + 1) for v in row] for row in term])
    for _ in range(halvings):
        integral = _add(integral, _mul(Ad, integral))
        Ad = _mul(Ad, Ad)
    return Ad, [sum(a * b for a, b in zip(row, B)) for row in integral]


def _diagonal(values):
    return [[v if i == j else 0.0 for j in range(len(values))] for i, v in enumerate(values)]


def _mul(X, Y):
    return [[sum(a * b for a, b in zip(row, column)) for column in zip(*Y)] for row in X]


def _add(X, Y):
    return [[a + b for a, b in zip(rx, ry)] for rx, ry in zip(X, Y)]


def _sub(X, Y):
    return [[a - b for a, b in zip(rx, ry)] for rx, ry in zip(X, Y)]


def _transpose(X):
    return [list(column) for column in zip(*X)]


def _inverse2(S):
    (a, b), (c, d) = S
    det = a * d - b * c
    return [[d / det, -b / det], [-c / det, a / det]]
