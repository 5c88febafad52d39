"""How long the on-brick watchdog leaves the motors running after the master freezes.

    python benchmarks/watchdog_reaction.py [--rounds 5]

Each round: a simulated brick in this process with the watchdog uploaded and started
(``singletrack hil watchdog``), ``singletrack run`` of the robot alone at a constant 3 V in
its own process group, SIGSTOP to it at a random moment of a step once the motors run, then the time until the brick's
motors are at 0, and the same from the last motor command the brick received (what the
watchdog counts from). Printed: the median and the largest over the rounds; ``TIMEOUT_MS``
and at most one step of the run (the last command may have come a step before the freeze)
bound them.
"""

import argparse
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hil.twin import Twin, TwinSettings  # noqa: E402 (the checkout, put first above)
from hil.watchdog import TIMEOUT  # noqa: E402

STEP = 0.05  # s, the run's step


def singletrack():
    return str(Path(sys.executable).with_name("singletrack"))


def one_round(folder: Path) -> tuple[float, float]:
    """(s from SIGSTOP to the motors at 0, s from the last command the brick saw)."""
    twin = Twin(TwinSettings(port=0, release_at=1e9)).start()
    try:
        subprocess.run([singletrack(), "hil", "watchdog", "--server-port", str(twin.port)], check=True,
                       capture_output=True)
        folder.mkdir()
        scenario = folder / "drive.yaml"
        scenario.write_text(yaml.safe_dump({"name": "drive", "components": {"robot": {
            "fmu": "NXTRobot", "parameters": {"server_port": twin.port}, "start": {"U": 3.0}}},
            "experiment": {"stop": 60.0, "step": STEP}}))
        run = subprocess.Popen([singletrack(), "run", str(scenario), "-o", str(folder / "out"), "--no-plots"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            while twin.plant.power[0] == 0:
                time.sleep(0.005)
            time.sleep(0.5 + random.uniform(0.0, STEP))  # anywhere in a step
            os.killpg(run.pid, signal.SIGSTOP)
            frozen = time.perf_counter()
            while twin.plant.power[0] != 0:
                time.sleep(0.001)
            stopped = time.perf_counter()
            with twin.plant.lock:
                since_command = twin.plant.time - twin.plant.watchdog.heard
        finally:
            os.killpg(run.pid, signal.SIGKILL)
            run.wait()
        return stopped - frozen, since_command
    finally:
        twin.stop()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    freezes, commands = [], []
    with tempfile.TemporaryDirectory() as folder:
        for index in range(args.rounds):
            after_freeze, after_command = one_round(Path(folder) / str(index))
            freezes.append(after_freeze)
            commands.append(after_command)
    print(f"watchdog TIMEOUT_MS {1000 * TIMEOUT:.0f}, step {1000 * STEP:.0f} ms, {args.rounds} rounds")
    print(f"from SIGSTOP to motors at 0: median {1000 * statistics.median(freezes):.0f} ms, "
          f"max {1000 * max(freezes):.0f} ms")
    print(f"from the last command to motors at 0 (the brick's clock): median {1000 * statistics.median(commands):.0f} "
          f"ms, max {1000 * max(commands):.0f} ms")


if __name__ == "__main__":
    main()
