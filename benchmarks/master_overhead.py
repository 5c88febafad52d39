"""The master's cost: motor + body + gyro + encoder at 1 ms.

    python benchmarks/master_overhead.py            # 10 s simulated
    python benchmarks/master_overhead.py --hour     # also one simulated hour: memory

Prints wall time, real-time factor, microseconds per macro step, and the time inside
FMU calls (fmpy and the FMUs) against the master's own (everything else: ordering,
signals, recording, the CSV; with every call timed, which adds to the master's share).
Target: a one-hour run with resident memory under 300 MB.
"""

import argparse
import resource
import tempfile
from pathlib import Path

import cosim

ROOT = Path(__file__).resolve().parent.parent


def scenario(stop: float) -> dict:
    """The hanging robot with its sensors, driven by a PRBS voltage."""
    return {
        "include": str(ROOT / "scenarios" / "params" / "robot.yaml"),
        "components": {
            "body": {"start": {"phi_B": 3.1415926, "tau_ext": 0, "v": 0, "alpha": 0, "alpha_dot": 0},
                     "parameters": {"ground_contact": False}},
            "gyro": {"fmu": "GyroSensor"},
            "encoder": {"fmu": "Encoder"}},
        "connections": ["body.omega_B -> gyro.omega", {"from": "motor.i", "to": "gyro.load", "gain": 2.0},
                        "body.phi_rel -> encoder.phi"],
        "inputs": {"motor.U": {"signal": "prbs", "amplitude": 4.0, "bit_time": 0.2}},
        "experiment": {"stop": stop, "step": 0.001},
    }


def measure(stop: float, folder: Path) -> dict:
    return cosim.run(scenario(stop), folder / "out", progress=False, timing=True).summary


def report(summary: dict):
    steps, wall, loop = summary["macro_steps"], summary["wall_time_s"], summary["step_loop_time_s"]
    in_fmus = sum(summary["fmu_call_time_s"].values())
    master = summary["master_time_s"]
    print(f"simulated {summary['simulated_time_s']:g} s in {wall:.2f} s wall ({wall - loop:.2f} s of it "
          f"set-up): real-time factor {summary['real_time_factor']:.1f}, "
          f"{1e6 * loop / steps:.1f} us per macro step")
    print(f"  inside FMU calls {in_fmus:.2f} s ({1e6 * in_fmus / steps:.1f} us/step), master "
          f"{master:.2f} s ({1e6 * master / steps:.1f} us/step): master / FMU = {master / in_fmus:.0%}")
    for name, seconds in summary["fmu_call_time_s"].items():
        print(f"    {name:<8} {1e6 * seconds / steps:6.1f} us/step")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hour", action="store_true", help="also run one simulated hour (minutes)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        report(measure(10.0, Path(folder)))
        if args.hour:
            summary = measure(3600.0, Path(folder))
            report(summary)
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            size = (Path(folder) / "out" / "result.csv").stat().st_size / 1e6
            print(f"  peak resident memory {peak:.0f} MB; CSV {size:.0f} MB, {summary['rows']} rows")


if __name__ == "__main__":
    main()
