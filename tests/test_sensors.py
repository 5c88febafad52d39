"""The gyro and encoder FMUs: offset, noise, saturation, drift, sampling, quantisation."""

import math

import numpy as np
import pytest

from helpers import run

SENSITIVITY = 180 / math.pi


def counts(sensor, seconds, inputs=None, step=3e-3):
    _, rows = run(sensor, step, round(seconds / step), ["counts", "offset_actual"], inputs)
    return np.array(rows)


def test_offset_and_noise_at_rest(load):
    data = counts(load("GyroSensor", bias_random_walk=0.0, noise_std=2.0), 30.0)
    mean, std = data[:, 0].mean(), data[:, 0].std()
    expected_std = math.sqrt(2.0 ** 2 + 1 / 12)  # white noise plus rounding
    assert mean == pytest.approx(595.0, abs=4 * expected_std / math.sqrt(len(data)))
    assert std == pytest.approx(expected_std, rel=0.05)
    assert np.all(data[:, 0] == np.round(data[:, 0])), "readings are whole counts"


def test_one_count_per_degree_per_second_and_saturation(load):
    sensor = load("GyroSensor", bias_random_walk=0.0, noise_std=0.0)
    for rate, reading in ((1.0, 595 + round(SENSITIVITY)), (-2.0, 595 - round(2 * SENSITIVITY)),
                          (10.0, 595 + 360), (-10.0, 595 - 360)):
        data = counts(sensor, 0.03, {"omega": rate})
        assert data[-1, 0] == reading


def test_drift_is_a_random_walk_of_the_stated_intensity(load):
    sensor = load("GyroSensor", bias_random_walk=0.5, noise_std=0.0, seed=7)
    offset = counts(sensor, 60.0)[:, 1]
    increments = np.diff(offset)
    assert increments.std() == pytest.approx(0.5 * math.sqrt(3e-3), rel=0.05)
    assert abs(increments.mean()) < 4 * 0.5 * math.sqrt(3e-3) / math.sqrt(len(increments))


@pytest.mark.parametrize("current", [1.5, -1.5])
def test_motor_load_moves_the_offset(load, current):
    """The battery sags whichever way the current flows: the offset moves with |load|."""
    sensor = load("GyroSensor", bias_random_walk=0.0, noise_std=0.0)
    assert counts(sensor, 0.01, {"load": current})[-1, 1] == pytest.approx(595.0 - 2.0 * 1.5)


def test_sample_and_hold(load):
    """With 1 ms steps the reading changes only at multiples of the 3 ms sample period."""
    sensor = load("GyroSensor", noise_std=3.0)
    times, rows = run(sensor, 1e-3, 600, ["counts"])
    changes = [t for t, a, b in zip(times[1:], rows, rows[1:]) if a != b]
    assert len(changes) > 100
    assert all(abs(t / 3e-3 - round(t / 3e-3)) < 1e-6 for t in changes)


def test_seed_repeats_the_noise(load):
    first, again, other = (counts(load("GyroSensor", seed=s), 1.0)[:, 0] for s in (3, 3, 4))
    assert np.array_equal(first, again)
    assert not np.array_equal(first, other)


@pytest.mark.parametrize("degrees, count", [(0.0, 0), (0.4, 0), (1.0, 1), (359.5, 359), (720.0, 720),
                                            (-0.4, -1), (-1.0, -1), (-90.5, -91)])
def test_encoder_counts_whole_degrees(load, degrees, count):
    encoder = load("Encoder")
    encoder.set({"phi": math.radians(degrees)})
    assert encoder.get("count") == count
    assert encoder.get("angle") == pytest.approx(math.radians(count), abs=1e-15)
