"""cosim.signals.make_signal against hand-computed values."""

import math

import numpy as np
import pytest

from cosim.scenario import ScenarioError, load_scenario
from cosim.signals import make_signal


def signal(base_dir=None, **options):
    """The signal ``options`` give, read as a scenario's input is (the schema's defaults filled in)."""
    scenario = load_scenario({"components": {"m": {"fmu": "X.fmu"}}, "inputs": {"m.u": options},
                              "experiment": {"stop": 1.0, "step": 0.1}}, folder=base_dir)
    return make_signal(scenario.inputs[0], base_dir)


def test_constant():
    f = signal(signal="constant", value=2.5)
    assert [f(t) for t in (0.0, 1.0, 1e6)] == [2.5, 2.5, 2.5]


def test_step_switches_at_its_time():
    f = signal(signal="step", time=0.5, before=-1.0, after=3.0)
    assert f(0.0) == -1.0
    assert f(0.4999) == -1.0
    assert f(0.5) == 3.0
    assert f(0.5 - 1e-13) == 3.0, "a communication point a rounding error early counts as at the step"
    assert f(10.0) == 3.0
    assert signal(signal="step", time=1.0, after=2.0)(0.0) == 0.0, "before defaults to 0"


def test_ramp_with_start_end_and_offset():
    f = signal(signal="ramp", slope=2.0, start_time=1.0, end_time=3.0, offset=1.0)
    assert f(0.0) == 1.0
    assert f(1.0) == 1.0
    assert f(2.0) == pytest.approx(3.0)
    assert f(3.0) == pytest.approx(5.0)
    assert f(7.0) == pytest.approx(5.0), "held after end_time"
    g = signal(signal="ramp", slope=-0.5)
    assert g(4.0) == pytest.approx(-2.0), "no end: ramps for ever from t = 0"


def test_sine_amplitude_frequency_phase_offset():
    f = signal(signal="sine", amplitude=2.0, frequency=0.5, phase=math.pi / 2, offset=1.0)
    # 1 + 2 sin(pi t + pi/2) = 1 + 2 cos(pi t)
    assert f(0.0) == pytest.approx(3.0)
    assert f(0.5) == pytest.approx(1.0, abs=1e-12)
    assert f(1.0) == pytest.approx(-1.0)
    assert f(2.0) == pytest.approx(3.0)


def test_chirp_phase_is_the_integral_of_a_linear_frequency():
    # f0 = 0, f1 = 2 Hz over 1 s: phase = 2 pi t^2 while sweeping, then 2 pi (1 + 2 (t - 1))
    f = signal(signal="chirp", amplitude=3.0, f0=0.0, f1=2.0, duration=1.0)
    assert f(0.0) == pytest.approx(0.0, abs=1e-12)
    assert f(0.5) == pytest.approx(3.0)  # sin(pi/2)
    assert f(math.sqrt(0.75)) == pytest.approx(-3.0)  # phase 3 pi / 2
    assert f(1.125) == pytest.approx(3.0)  # 2 pi * 1.25
    assert f(1.375) == pytest.approx(-3.0)  # 2 pi * 1.75
    assert f(1.0 - 1e-9) == pytest.approx(f(1.0 + 1e-9), abs=1e-6), "continuous at the end of the sweep"


def prbs_bits(order, seed=1):
    f = signal(signal="prbs", amplitude=1.0, bit_time=0.01, order=order, seed=seed)
    period = 2 ** order - 1
    return np.array([f((k + 0.5) * 0.01) > 0 for k in range(2 * period)], dtype=np.int64)


@pytest.mark.parametrize("order", range(3, 17))
def test_prbs_is_maximal_length(order):
    """An m-sequence: period 2^n - 1, 2^(n-1) ones and 2^(n-1) - 1 zeros per period, and every
    non-zero n-bit pattern exactly once among the windows of one period."""
    bits = prbs_bits(order)
    period = 2 ** order - 1
    one_period = bits[:period]
    assert np.array_equal(bits[period:], one_period), "it repeats after 2^n - 1 bits"
    assert int(one_period.sum()) == 2 ** (order - 1)
    assert period - int(one_period.sum()) == 2 ** (order - 1) - 1
    wrapped = np.concatenate([one_period, one_period[:order - 1]])
    windows = np.zeros(period, dtype=np.int64)
    for j in range(order):
        windows = (windows << 1) | wrapped[j:j + period]
    assert len(set(windows.tolist())) == period and 0 not in set(windows.tolist())


def test_prbs_levels_bit_time_and_seed():
    f = signal(signal="prbs", amplitude=0.5, bit_time=0.1, order=4, offset=2.0)
    values = {round(f(0.05 + 0.1 * k), 12) for k in range(15)}
    assert values == {1.5, 2.5}
    assert f(0.1) == f(0.15) and f(0.3 - 1e-12) == f(0.25), "constant over a bit"
    other = signal(signal="prbs", amplitude=1.0, bit_time=0.01, order=5, seed=7)
    assert [other((k + 0.5) * 0.01) for k in range(31)] != [prbs_bits(5)[k] * 2 - 1 for k in range(31)]
    with pytest.raises(ScenarioError, match=r"^inputs\.m\.u: seed 16 must be below 2\^order = 16"):
        signal(signal="prbs", amplitude=1.0, bit_time=0.01, order=4, seed=16)


def test_inline_table_linear_interpolation_and_clamping():
    f = signal(signal="table", times=[0.0, 1.0, 3.0], values=[0.0, 10.0, -10.0])
    assert f(-1.0) == 0.0
    assert f(0.5) == pytest.approx(5.0)
    assert f(1.0) == pytest.approx(10.0)
    assert f(2.0) == pytest.approx(0.0)
    assert f(2.5) == pytest.approx(-5.0)
    assert f(3.0) == -10.0
    assert f(99.0) == -10.0


def test_inline_table_previous_interpolation_holds_the_last_value():
    f = signal(signal="table", times=[0.0, 1.0, 3.0], values=[0.0, 10.0, -10.0], interpolation="previous")
    assert f(0.999) == 0.0
    assert f(1.0) == 10.0
    assert f(2.999) == 10.0
    assert f(3.0) == -10.0
    assert f(-5.0) == 0.0


@pytest.mark.parametrize("times", [[0.0, 1.0, 1.0], [0.0, 2.0, 1.0]])
def test_inline_table_times_must_increase_strictly(times):
    with pytest.raises(ScenarioError, match=r"^inputs\.m\.u: the times must increase strictly"):
        signal(signal="table", times=times, values=[1.0, 2.0, 3.0])


def test_inline_table_needs_one_value_per_time():
    with pytest.raises(ScenarioError, match="3 times but 2 values"):
        signal(signal="table", times=[0.0, 1.0, 2.0], values=[1.0, 2.0])


def test_csv_table_relative_to_the_base_folder(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "u.csv").write_text("time, u\n0,1\n2,5\n4,5\n5,-5\n")
    f = signal(tmp_path, signal="table", file="data/u.csv")
    assert f(-1.0) == 1.0
    assert f(1.0) == pytest.approx(3.0)
    assert f(3.0) == pytest.approx(5.0)
    assert f(4.5) == pytest.approx(0.0)
    assert f(6.0) == -5.0
    g = signal(tmp_path, signal="table", file="data/u.csv", interpolation="previous")
    assert (g(1.9), g(2.0), g(4.9)) == (1.0, 5.0, 5.0)


def test_csv_table_chooses_columns(tmp_path):
    (tmp_path / "t.csv").write_text("t,a,b\n0,0,100\n1,10,200\n")
    f = signal(tmp_path, signal="table", file="t.csv", time_column="t", column="b")
    assert f(0.25) == pytest.approx(125.0)
    with pytest.raises(ScenarioError, match="has no column 'c'"):
        signal(tmp_path, signal="table", file="t.csv", time_column="t", column="c")
    with pytest.raises(ScenarioError, match="has no time column 'time'"):
        signal(tmp_path, signal="table", file="t.csv", column="a")


def test_csv_table_refuses_bad_files(tmp_path):
    (tmp_path / "back.csv").write_text("time,u\n0,1\n2,2\n1,3\n")
    with pytest.raises(ScenarioError, match="must increase strictly"):
        signal(tmp_path, signal="table", file="back.csv")
    (tmp_path / "text.csv").write_text("time,u\n0,1\n1,high\n")
    with pytest.raises(ScenarioError, match=r"text\.csv:3: '1,high' is not numeric"):
        signal(tmp_path, signal="table", file="text.csv")
    (tmp_path / "short.csv").write_text("time,u\n0,1\n")
    with pytest.raises(ScenarioError, match="needs a header row and at least two rows"):
        signal(tmp_path, signal="table", file="short.csv")
    with pytest.raises(ScenarioError, match=r"^inputs\.m\.u: cannot read the table .*missing\.csv"):
        signal(tmp_path, signal="table", file="missing.csv")
