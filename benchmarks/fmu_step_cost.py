"""Cost of one doStep of each FMU through fmpy (median over many calls, microseconds).

    python benchmarks/fmu_step_cost.py [--steps N]

Each FMU is stepped at 1 ms with typical inputs held; the fmpy doStep call alone is timed.
The Encoder has no dynamics, so its figure is the pythonfmu/fmpy call overhead; the
ratio column is each FMU's cost relative to it.
"""

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from cosim.slave import FmuSlave
from fmus import FMU_NAMES
from fmus.build import build_all

INPUTS = {
    "DCMotor": {"U": 6.0, "omega": 3.0},
    "ReactionWheelBody": {"tau": 0.0},  # upright equilibrium: integrated every step, never lying
    "GyroGimbal": {"omega_G_cmd": 0.5},
    "PlanarKinematics": {"v_cmd": 1.0, "alpha_cmd": 0.1},
    "GyroSensor": {"omega": 0.2},
    "Encoder": {"phi": 1.0},
    "BalanceController": {"gyro_counts": 600, "encoder_count": 10},
    "StateFeedback": {"phi_B": 0.01},
    "GimbalFeedback": {"phi_B": 0.01},
    "SteeringController": {"v": 1.0, "theta": 0.1},
}


START = {"BalanceController": {"calibration_time": 0.0, "estimator": 1, "sample_period": 0.001}}


def step_cost(path: Path, inputs: dict, steps: int) -> list[float]:
    """doStep times in microseconds; the BalanceController samples (Kalman) at every step."""
    with FmuSlave(path) as slave:
        slave.initialize(start_values=START.get(path.stem, {}))
        slave.set(inputs)
        fmu, samples, t = slave._fmu, [], 0.0
        for _ in range(steps):
            start = time.perf_counter_ns()
            fmu.doStep(t, 1e-3)
            samples.append((time.perf_counter_ns() - start) / 1000.0)
            t += 1e-3
    return samples


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        build_all(Path(folder))
        costs = {name: step_cost(Path(folder) / f"{name}.fmu", INPUTS[name], args.steps)
                 for name in FMU_NAMES}
    baseline = statistics.median(costs["Encoder"])
    print(f"doStep through fmpy, 1 ms step, {args.steps} calls each")
    print(f"{'FMU':<20}{'median us':>10}{'p95 us':>10}{'x Encoder':>11}")
    for name, samples in costs.items():
        median = statistics.median(samples)
        p95 = statistics.quantiles(samples, n=20)[-1]
        print(f"{name:<20}{median:>10.1f}{p95:>10.1f}{median / baseline:>11.2f}")


if __name__ == "__main__":
    main()
