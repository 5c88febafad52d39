"""The simulated brick against the real nxt-python client over its socket backend, on the wall clock."""

import math
import struct
import subprocess
import time

import nxt.error
import nxt.locator
import nxt.motor
import nxt.sensor
import pytest

from helpers import console_script
from hil.twin import Twin, TwinSettings

pytestmark = pytest.mark.realtime


@pytest.fixture
def twin():
    server = Twin(TwinSettings(port=0, latency=0.005, jitter=0.001, release_at=1e9)).start()
    yield server
    server.stop()


def connect(server):
    return nxt.locator.find(backends=["socket"], server_port=server.port, config=None)


def run_motors(brick, power):
    for port in (nxt.motor.Port.A, nxt.motor.Port.B):
        brick.set_output_state(port, power, nxt.motor.Mode.ON, nxt.motor.RegulationMode.IDLE, 0,
                               nxt.motor.RunState.RUNNING, 0)


def test_nxt_python_finds_and_reads_the_twin(twin):
    brick = connect(twin)
    name, address, _, _ = brick.get_device_info()
    assert name == "NXT-twin" and address.startswith("00:16:53")
    assert brick._sock.type == "ipusb"
    assert brick.get_battery_level() == 8200
    assert brick.keep_alive() > 0
    brick.set_input_mode(nxt.sensor.Port.S1, nxt.sensor.Type.ANGLE, nxt.sensor.Mode.RAW)
    readings = [brick.get_input_values(nxt.sensor.Port.S1)[5] for _ in range(20)]
    assert abs(sum(readings) / len(readings) - 595) < 3, "the gyro at rest reads its offset"
    brick.close()


def test_motors_turn_the_wheel_and_load_the_battery(twin):
    brick = connect(twin)
    run_motors(brick, 100)
    time.sleep(0.4)
    tacho = brick.get_output_state(nxt.motor.Port.A)[7]
    assert tacho > 45, "the wheel turned"
    assert brick.get_battery_level() < 8200, "the battery sags under load"
    started = time.perf_counter()
    brick.reset_motor_position(nxt.motor.Port.A, False)
    after = brick.get_output_state(nxt.motor.Port.A)[7]
    turned = math.degrees(20.0) * (time.perf_counter() - started)  # at most: 20 rad/s is above no-load speed
    assert abs(after) <= turned + 1, "the count starts again from zero (the wheel still turns)"
    run_motors(brick, 0)
    brick.close()


def _get_input_values(port):
    from nxt.telegram import Opcode, Telegram
    telegram = Telegram(Opcode.DIRECT_GET_IN_VALS)
    telegram.add_u8(port)
    return telegram


def test_error_statuses_for_bad_requests(twin):
    brick = connect(twin)
    with pytest.raises(nxt.error.DirectProtocolError, match="bad input or output"):
        brick._cmd(_get_input_values(9))  # a port the NXT does not have
    assert twin.answer(bytes((0x00, 0x77))) == bytes((0x02, 0x77, 0xBE)), "unknown opcode"
    assert twin.answer(bytes((0x00,))) == bytes((0x02, 0x00, 0xBF)), "insane packet"
    assert twin.answer(bytes((0x00, 0x07))) == bytes((0x02, 0x07, 0xBF)), "a telegram cut short"
    brick.close()


def test_latency_per_request(twin):
    brick = connect(twin)
    start = time.perf_counter()
    for _ in range(20):
        brick.get_battery_level()
    per_request = (time.perf_counter() - start) / 20
    assert 0.005 <= per_request < 0.05
    brick.close()


def test_link_drop_leaves_the_client_without_an_answer():
    server = Twin(TwinSettings(port=0, latency=0.001, jitter=0.0, drop_at=0.2, release_at=1e9)).start()
    try:
        brick = connect(server)
        brick._sock._sock.settimeout(1.0)
        assert brick.get_battery_level() > 0
        time.sleep(0.3)
        with pytest.raises((TimeoutError, OSError, nxt.error.ProtocolError, struct.error)):
            brick.get_battery_level()
    finally:
        server.stop()


def test_a_port_in_use_is_one_line(twin):
    result = subprocess.run([console_script("singletrack"), "twin", "--port", str(twin.port)], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 1
    assert "cannot serve on 127.0.0.1" in result.stderr and len(result.stderr.strip().splitlines()) == 1
