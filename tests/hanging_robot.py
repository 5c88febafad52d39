"""An independent generator of a real robot's identification log: the robot hanging upside
down (thesis 3.4, Fig. 18), its two motors driven by a PRBS voltage, written from the
thesis's equations (eq. 1 with inductance, eq. 9), integrated by scipy's solve_ivp at
rtol 1e-10, not by our FMUs. The robot is not the one of our defaults: its body, wheel
and motors are 20 % off, and its sensors are those of a real brick: a gyro with its own
offset, white noise, a random-walk drift and a battery-sag term on the motors' |current|,
read when the log is written; a tacho counting whole degrees from 0 at the first sample.

States: phi_B, omega_B, phi_W, omega_W (absolute, as eq. 9) and one current a motor:

    L di_k/dt = U - k_e (omega_W - omega_B) - R i_k - c3 (k_t i_k)^3,      tau = sum_k k_t i_k

(the NXT motor as the thesis measured it: ``c3 (k_t i)^3`` the driver's drop that bends its
stall curve, eq. 43)
    J_B omega_B' = (m_B + m_W) l_1 g sin(phi_B) - tau + k_W omega_W - (k_W + k_B) omega_B
    J_W omega_W' = tau - k_W (omega_W - omega_B)
"""

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from fmus import robot

OFF = 0.2  # how far the robot is from our defaults


def true_body() -> dict:
    """Table 4's body, every parameter 20 % off (up or down)."""
    b = robot.BODY
    return {"J_B": b["J_B"] * (1 + OFF), "J_W": b["J_W"] * (1 - OFF), "k_B": b["k_B"] * (1 + OFF),
            "k_W": b["k_W"] * (1 + OFF), "l_1": b["l_1"] * (1 - OFF), "m_B": b["m_B"] * (1 + OFF),
            "m_W": b["m_W"] * (1 - OFF)}


def true_motor() -> dict:
    """One NXT motor 20 % off our model's (fmus.robot.MOTOR, read now: it is being recalibrated)."""
    m = robot.MOTOR
    k = m["k_e"] * (1 + OFF)  # k_t = k_e in SI units
    return {"k_e": k, "k_t": k, "R": m["R"] * (1 - OFF), "L": m["L"] * (1 + OFF), "c3": m["c3"] * (1 + OFF)}


@dataclass
class Gyro:
    """A HiTechnic gyro unlike our FMU's defaults, in counts."""
    offset: float = 601.3
    sensitivity: float = 180.0 / math.pi
    noise: float = 1.0  # white, standard deviation
    random_walk: float = 0.3  # drift: its standard deviation after 1 s
    load: float = -3.0  # per ampere of the motors' summed |current|


@dataclass
class Log:
    time: np.ndarray
    voltage: np.ndarray
    gyro: np.ndarray  # counts
    tacho: np.ndarray  # whole degrees, 0 at the first sample
    truth: dict = field(default_factory=dict)  # the states at the samples

    def csv(self, path, *truth):
        """The log as a CSV file (time, U, gyro, tacho), with the named ``truth`` columns too."""
        rows = np.column_stack([self.time, self.voltage, self.gyro, self.tacho, *(self.truth[name] for name in truth)])
        np.savetxt(path, rows, delimiter=",", header=",".join(["time", "U", "gyro", "tacho", *truth]), comments="",
                   fmt="%.10g")
        return path


def prbs(samples: int, bit_samples: int, amplitude: float, rng) -> np.ndarray:
    """A random binary voltage, each level held ``bit_samples`` samples, zero before the first bit."""
    bits = amplitude * rng.choice([-1.0, 1.0], size=samples // bit_samples + 1)
    voltage = np.repeat(bits, bit_samples)[:samples]
    voltage[:bit_samples] = 0.0  # hanging at rest first, as a real log starts
    return voltage


def hanging_log(seed: int, duration=6.0, period=0.01, bit_time=0.2, amplitude=4.0, body=None, motors=None,
                gyro: Gyro | None = None) -> Log:
    """The log of one experiment; ``seed`` draws the PRBS and the sensors' noise."""
    rng = np.random.default_rng(seed)
    body = body or true_body()
    motors = motors or (true_motor(), true_motor())
    gyro = gyro or Gyro()
    samples = round(duration / period)
    time = np.arange(samples) * period
    voltage = prbs(samples, round(bit_time / period), amplitude, rng)
    M = (body["m_B"] + body["m_W"]) * body["l_1"]

    def derivative(t, x, U):
        phi_B, omega_B, _, omega_W, *currents = x
        relative = omega_W - omega_B
        tau = sum(m["k_t"] * i for m, i in zip(motors, currents))
        return [omega_B,
                (M * robot.G * math.sin(phi_B) - tau + body["k_W"] * omega_W - (body["k_W"] + body["k_B"]) * omega_B)
                / body["J_B"],
                omega_W,
                (tau - body["k_W"] * relative) / body["J_W"],
                *[(U - m["k_e"] * relative - m["R"] * i - m["c3"] * (m["k_t"] * i) ** 3) / m["L"]
                  for m, i in zip(motors, currents)]]

    state = [math.pi, 0.0, 1.234, 0.0] + [0.0] * len(motors)  # the wheel's angle is anywhere
    states = [state]
    for k in range(samples - 1):  # the voltage held over each sample interval, as the brick holds it
        solution = solve_ivp(derivative, (time[k], time[k + 1]), state, args=(voltage[k],), method="DOP853",
                             rtol=1e-10, atol=1e-12)
        state = solution.y[:, -1]
        states.append(state)
    phi_B, omega_B, phi_W, omega_W, *currents = np.array(states).T
    load = np.sum(np.abs(currents), axis=0)
    drift = np.cumsum(rng.normal(0.0, gyro.random_walk * math.sqrt(period), samples))
    counts = np.round(gyro.offset + drift + gyro.load * load + gyro.sensitivity * omega_B
                      + rng.normal(0.0, gyro.noise, samples))
    phi_rel = phi_W - phi_B
    tacho = np.floor(np.degrees(phi_rel - phi_rel[0]) + rng.uniform())  # the first count: 0
    return Log(time, voltage, counts, tacho, {"phi_B": phi_B, "omega_B": omega_B, "omega_W": omega_W,
                                              "phi_rel": phi_rel, "load": load})


def motor_curves(motor: dict, seed: int, noise_torque=0.002, noise_speed=0.02):
    """One motor's stall torques and no-load speeds at 1..8 V, measured with noise (thesis 3.2)."""
    rng = np.random.default_rng(seed)
    volts = np.linspace(1.0, 8.0, 15)
    # at stall U = c3 tau^3 + (R / k_t) tau: the one real root of each
    roots = [np.roots([motor["c3"], 0.0, motor["R"] / motor["k_t"], -u]) for u in volts]
    stall = np.array([r[np.abs(r.imag) < 1e-9].real[0] for r in roots])
    stall = stall + rng.normal(0.0, noise_torque, volts.size)
    no_load = volts / motor["k_e"] + rng.normal(0.0, noise_speed, volts.size)
    return volts, stall, no_load
