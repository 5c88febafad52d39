"""HiTechnic NXT gyro sensor (thesis 3.3): true lean rate in, raw ADC counts out.

The brick samples the sensor every ``sample_period`` and holds the value. A sample is

    counts = clip(round(offset + bias + load_sensitivity * |load|
                        + sensitivity * clip(omega, +-omega_range) + noise), 0, 1023)

``bias`` is a random walk (its spread after 1 s is ``bias_random_walk`` counts),
the drift the thesis fought with; ``load`` is the motors' current, whose battery sag
moves the offset (thesis Fig. 16) whichever way the current flows; ``noise`` is white
and Gaussian. ``seed`` makes the noise repeatable. The sensitivity of 1 count per deg/s
is 180/pi counts per rad/s.
"""

import math
import random

from pythonfmu import Fmi2Variability, Integer
from pythonfmu.default_experiment import DefaultExperiment

from .plumbing import SingletrackSlave
from .robot import GYRO

ADC_MAX = 1023


class GyroSensor(SingletrackSlave):
    """HiTechnic gyro: offset, drift, load dependence, noise, saturation, quantisation, sampling."""

    description = "HiTechnic NXT gyro sensor: lean rate to raw counts with offset, drift and noise"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.001)
    internal_state = ("_rng", "_bias", "_samples", "_elapsed", "_counts", "_offset_actual")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("offset", GYRO["offset"], "1", "raw reading at rest, in counts (thesis 3.3.1)",
                       minimum=0.0, maximum=ADC_MAX)
        self.parameter("sensitivity", GYRO["sensitivity"], "s/rad", "counts per rad/s (1 count per deg/s)",
                       above=0.0)
        self.parameter("omega_range", 2.0 * math.pi, "rad/s", "measuring range: the rate saturates "
                       "at +-omega_range (360 deg/s)", above=0.0)
        self.parameter("noise_std", GYRO["noise_std"], "1", "standard deviation of the white noise, in counts",
                       minimum=0.0)
        self.parameter("bias_random_walk", GYRO["bias_random_walk"], "1", "random walk of the offset: standard deviation "
                       "of its drift after 1 s, in counts (it grows with the square root of time)",
                       minimum=0.0)
        self.parameter("load_sensitivity", -2.0, "1/A", "offset change per ampere of motor current "
                       "either way, in counts (battery sag)")
        self.parameter("sample_period", 0.003, "s", "period at which the brick samples the sensor",
                       above=0.0)
        self.integer_parameter("seed", 1, "seed of the noise and drift generator", minimum=0)
        self.input("omega", 0.0, "rad/s", "true lean rate of the body about the sensor's axis")
        self.input("load", 0.0, "A", "motor current drawn from the battery (its magnitude sags the supply)")
        self.output("counts", None, "raw sensor reading (10-bit ADC counts), held between samples",
                    kind=Integer, variability=Fmi2Variability.discrete, getter=lambda: self._counts)
        self.output("offset_actual", "1", "present offset of the sensor in counts (offset + drift + "
                    "load effect), the truth an estimator tries to find",
                    variability=Fmi2Variability.discrete, getter=lambda: self._offset_actual)
        self._rng = random.Random()
        self._bias = 0.0
        self._samples = 0
        self._elapsed = 0.0
        self._counts = 0
        self._offset_actual = 0.0

    def initialize(self):
        self._rng = random.Random(self.seed)
        self._sample()

    def advance(self, time, step):
        self._elapsed += step
        while (self._samples + 1) * self.sample_period <= self._elapsed + 1e-9 * self.sample_period:
            self._samples += 1
            self._bias += self.bias_random_walk * math.sqrt(self.sample_period) * self._rng.gauss(0.0, 1.0)
            self._sample()

    def _sample(self):
        rate = min(max(self.omega, -self.omega_range), self.omega_range)
        self._offset_actual = self.offset + self._bias + self.load_sensitivity * abs(self.load)
        reading = self._offset_actual + self.sensitivity * rate + self.noise_std * self._rng.gauss(0.0, 1.0)
        self._counts = min(max(round(reading), 0), ADC_MAX)
