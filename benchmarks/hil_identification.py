"""How close identification on the hardware comes to the robot: the HIL identification scenarios
against a simulated brick whose robot is off our defaults (tests/test_hil_identification.py's),
then ``singletrack identify --hil robot`` on their logs.

    python benchmarks/hil_identification.py [--rounds 3]

Each round: the hanging robot under its PRBS (grey box, and the same log fitted as if each
row's time were its samples' moment: --input robot.U --gyro robot.gyro_counts --tacho
robot.encoder_count), the free swing (pendulum), the motor staircase (no-load speed and
stall curve), then the hanging robot with that motor, fitted as README's walk does (the motor
from the no-load curve, R fitted with the body), each brick in its own process. Printed: each estimate's error against the
brick's value, in percent, and whether the 95 % interval holds the value.
"""

import argparse
import re
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from fmus import robot  # noqa: E402 (the checkout, put first above)
from test_hil_identification import BODY, BRICKS, MASS, MOTOR  # noqa: E402


def singletrack(*args) -> str:
    done = subprocess.run(["singletrack", *map(str, args)], capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(done.stderr.strip())
    return done.stdout


#: The hanging robot with the motor of the motor curves' brick: the walk's whole chain.
CHAIN = BRICKS["hanging"] + [option for option in BRICKS["motor"] if option.startswith("--set")]


def play(experiment, folder, options=None) -> Path:
    brick = subprocess.Popen(["singletrack", "twin", "--port", "0", *(options or BRICKS[experiment]),
                              *(f"--set=body.{k}={v}" for k, v in BODY.items())], stdout=subprocess.PIPE, text=True)
    try:
        port = re.search(r"127\.0\.0\.1:(\d+)", brick.stdout.readline()).group(1)
        singletrack("run", ROOT / "scenarios" / f"hil_identification_{experiment}.yaml", "-o", folder / experiment,
                    "--set", f"robot.server_port={port}", "--set", "robot.require_watchdog=false")
    finally:
        brick.send_signal(signal.SIGINT)
        brick.communicate(timeout=30)
    return folder / experiment / "result.csv"


def written(folder) -> dict:
    document = yaml.safe_load((folder / "parameters.yaml").read_text())["components"]
    return {name: value for each in document.values() for name, value in each["parameters"].items()}


def error(found, true) -> str:
    return f"{100 * (found - true) / true:+.1f} %"


def greybox_row(report, name, true) -> str:
    line = re.search(rf"^\| {name} \| (\S+) \| \S+ \| (\S+) \.\. (\S+) \|", report, re.M)
    found, low, high = (float(v) for v in line.groups())
    return f"{name} {error(found, true)} ({'in' if low < true < high else 'outside'} its 95 % interval)"


def round_(folder: Path):
    log = play("hanging", folder)
    report = singletrack("identify", log, "--model", "greybox", "--hil", "robot", "-o", folder / "greybox")
    print("hanging, --hil:     ", "; ".join(greybox_row(report, name, BODY[name]) for name in BODY))
    report = singletrack("identify", log, "--model", "greybox", "--input", "robot.U", "--gyro", "robot.gyro_counts",
                         "--tacho", "robot.encoder_count", "-o", folder / "row_times")
    print("hanging, row times: ", "; ".join(greybox_row(report, name, BODY[name]) for name in BODY))
    log = play("swing", folder)
    report = singletrack("identify", log, "--model", "pendulum", "--hil", "robot", "--inertia", BODY["J_B"],
                         "--mass", MASS, "-o", folder / "pendulum")
    low, high = (float(v) for v in re.search(r"physical pendulum .*\(95 %: (\S+) \.\. (\S+) m", report).groups())
    true_period = 2 * 3.141592653589793 * (BODY["J_B"] / (MASS * robot.G * BODY["l_1"])) ** 0.5
    period = float(re.search(r"undamped swing period (\S+) s", report).group(1))
    print(f"swing:               period {error(period, true_period)}; l_1 {error(written(folder / 'pendulum')['l_1'], BODY['l_1'])} "
          f"({'in' if low < BODY['l_1'] < high else 'outside'} its 95 % interval)")
    log = play("motor", folder)
    singletrack("identify", log, "--model", "motor-no-load", "--hil", "robot", "-o", folder / "no_load")
    curve = written(folder / "no_load")
    report = singletrack("identify", log, "--model", "motor-stall", "--hil", "robot", "--set", f"J_W={BODY['J_W']}",
                         "-o", folder / "stall")
    stall = written(folder / "stall")
    k_e = robot.back_emf_constant(curve["s1"], curve["s0"], robot.MOTOR["U_max"])
    c3 = float(re.search(r"c3 = (\S+)", report).group(1))
    print(f"motor:               k_e {error(k_e, MOTOR['k_e'])}; c1 = R/k_t {error(stall['c1'], MOTOR['R'] / MOTOR['k_t'])}; "
          f"c3 {error(c3, robot.MOTOR['c3'])}")
    log = play("hanging", folder / "chain", CHAIN)
    report = singletrack("identify", log, "--model", "greybox", "--hil", "robot", "--parameters",
                         folder / "no_load" / "parameters.yaml", "--fit", "J_B,J_W,k_B,k_W,l_1,R", "-o", folder / "chain_fit")
    print("hanging, our motor: ", "; ".join(greybox_row(report, name, true) for name, true in {**BODY, "R": MOTOR["R"]}.items()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    for number in range(args.rounds):
        print(f"round {number + 1}")
        with tempfile.TemporaryDirectory() as folder:
            round_(Path(folder))


if __name__ == "__main__":
    main()
