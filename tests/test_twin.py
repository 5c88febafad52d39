"""The simulated brick against the real nxt-python client over its socket backend, on the wall clock."""

import math
import random
import shutil
import signal
import socket
import statistics
import struct
import subprocess
import time

import nxt.error
import nxt.locator
import nxt.motor
import nxt.sensor
import pytest

from helpers import cli, console_script, wait_for
from hil import watchdog
from hil.twin import Twin, TwinSettings

pytestmark = pytest.mark.realtime


@pytest.fixture
def twin():
    server = Twin(TwinSettings(port=0, latency=0.005, jitter=0.001, release_at=1e9)).start()
    yield server
    server.stop()


def connect(server):
    return nxt.locator.find(backends=["socket"], server_port=server.port, config=None)


def run_motors(brick, power, heartbeat=0):
    """A and B at ``power``, ``heartbeat`` in the turn ratio (as the adapter sends it); back once
    the brick has them (a request answered after the commands without reply)."""
    for port in (nxt.motor.Port.A, nxt.motor.Port.B):
        brick.set_output_state(port, power, nxt.motor.Mode.ON | nxt.motor.Mode.BRAKE, nxt.motor.RegulationMode.IDLE,
                               heartbeat, nxt.motor.RunState.RUNNING, 0)
    brick.keep_alive()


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
    with twin.plant.lock:
        assert twin.answer(bytes((0x00, 0x77))) == bytes((0x02, 0x77, 0xBE)), "unknown opcode"
        assert twin.answer(bytes((0x00,))) == bytes((0x02, 0x00, 0xBF)), "insane packet"
        assert twin.answer(bytes((0x00, 0x07))) == bytes((0x02, 0x07, 0xBF)), "a telegram cut short"
    brick.close()


def test_latency_per_request(twin):
    brick = connect(twin)
    durations = []
    for _ in range(20):
        started = time.perf_counter()
        brick.get_battery_level()
        durations.append(time.perf_counter() - started)
    assert min(durations) >= 0.005, "every reply waits the latency"
    # the median, as a loaded machine stalls single requests (measured 2026-12-25 at a load of 9
    # on 2 cores: medians 6 to 16 ms, means up to 23 ms, the slowest request 160 ms)
    assert statistics.median(durations) < 0.05
    brick.close()


def test_a_request_meets_the_robot_as_it_was_when_it_arrived_however_late_it_is_read(twin):
    """A busy machine may let the brick read a request tens of ms after it arrived (here its
    threads are held for 80 ms): the request is handled on the plant at its arrival, which the
    plant's own thread does not step past while the request waits."""
    handled_at = []  # the plant's time when each request was handled
    answer = twin.answer

    def answer_noting_the_plant_s_time(request, arrival=None):
        reply = answer(request, arrival)
        handled_at.append(twin.plant.time)
        return reply
    twin.answer = answer_noting_the_plant_s_time
    with raw_client(twin) as client:
        with twin.plant.lock:
            sent = time.perf_counter() - twin.plant._started  # on the plant's time axis
            client.sendall(BATTERY)
            time.sleep(0.08)
        assert receive(client, 5)[:3] == bytes((0x02, 0x0B, 0x00))
    # the plant's thread may take one step (1 ms) it began before the request came; read at
    # its reading, the request would meet the plant 80 ms later
    assert sent - 0.02 < handled_at[0] < sent + 0.003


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


# --- a twin that cannot be knocked over --------------------------------------------------------

BATTERY = bytes((0x00, 0x0B))  # get battery level; its reply: 02 0B 00 and the millivolts (u16)


def raw_client(server, timeout=2.0):
    return socket.create_connection(("127.0.0.1", server.port), timeout=timeout)


def receive(client, size):
    data = b""
    while len(data) < size:
        more = client.recv(size - len(data))
        if not more:
            break
        data += more
    return data


def test_several_telegrams_in_one_read_are_each_answered_in_order(twin):
    set_input_mode = bytes((0x80, 0x05, 0x00, 0x04, 0x00))  # no reply wanted
    unknown = bytes((0x00, 0x77))  # no NXT opcode: its two bytes, answered 0xBE
    keep_alive = bytes((0x00, 0x0D))
    with raw_client(twin) as client:
        client.sendall(set_input_mode + BATTERY + unknown + keep_alive)
        replies = receive(client, 5 + 3 + 7)
    assert replies[:3] == bytes((0x02, 0x0B, 0x00)) and struct.unpack("<H", replies[3:5])[0] == 8200
    assert replies[5:8] == bytes((0x02, 0x77, 0xBE)), "the unknown opcode answered, the rest not swallowed"
    assert replies[8:11] == bytes((0x02, 0x0D, 0x00))


def test_a_telegram_cut_across_reads_is_answered_whole(twin):
    with raw_client(twin) as client:
        client.sendall(BATTERY[:1])
        time.sleep(0.05)
        client.sendall(BATTERY[1:])
        assert receive(client, 5)[:3] == bytes((0x02, 0x0B, 0x00))


def test_a_half_sent_telegram_blocks_nobody_and_times_out():
    server = Twin(TwinSettings(port=0, latency=0.001, jitter=0.0, release_at=1e9, idle_timeout=0.5)).start()
    try:
        stuck = raw_client(server)
        stuck.sendall(bytes((0x00, 0x04, 0x00)))  # a set output state cut after its port
        brick = connect(server)  # a second client, meanwhile
        assert brick.get_battery_level() == 8200
        brick.close()
        stuck.settimeout(5.0)
        started = time.perf_counter()
        assert stuck.recv(16) == b"", "the silent client was closed"
        assert time.perf_counter() - started < 4.0
        stuck.close()
    finally:
        server.stop()


@pytest.fixture
def twin_process():
    """``singletrack twin`` in its own process, as its owner runs it: its port."""
    brick = subprocess.Popen([console_script("singletrack"), "twin", "--port", "0", "--latency", "0.002"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        yield brick, int(brick.stdout.readline().split("127.0.0.1:")[1].split()[0])
    finally:
        brick.kill()
        brick.communicate()


def test_fuzz_then_a_real_nxt_python_session(twin_process):
    """Random bytes, cut telegrams, resets with replies pending, a thousand connects (about 7 ms
    each for the twin to accept on this loaded machine): then the same server, not restarted,
    serves nxt-python as if nothing happened."""
    brick_process, port = twin_process
    rng = random.Random(16)

    def client():
        return socket.create_connection(("127.0.0.1", port), timeout=10)
    for _ in range(60):  # random bytes, then close
        with client() as each:
            each.sendall(rng.randbytes(rng.randint(1, 300)))
    for length in range(1, 12):  # a set output state cut short, then close
        with client() as each:
            each.sendall(bytes((0x00, 0x04, 0x00, 50, 0x03, 0x00, 0x00, 0x20, 0, 0, 0, 0))[:length])
    for _ in range(30):  # requests, then a reset (RST) while their replies are pending
        each = client()
        each.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        each.sendall(BATTERY * 20)
        each.close()
    for index in range(1000):  # connect and hang up; every tenth with a request it never reads
        with client() as each:
            if index % 10 == 0:
                each.sendall(BATTERY)
    brick = nxt.locator.find(backends=["socket"], server_port=port, config=None)  # the normal session
    brick._sock._sock.settimeout(30)  # behind the connects still queued
    assert brick.get_device_info()[0] == "NXT-twin"
    assert brick.get_battery_level() > 8000
    brick.set_input_mode(nxt.sensor.Port.S1, nxt.sensor.Type.ANGLE, nxt.sensor.Mode.RAW)
    readings = [brick.get_input_values(nxt.sensor.Port.S1)[5] for _ in range(10)]
    assert abs(sum(readings) / len(readings) - 595) < 5, "the gyro at rest reads its offset"
    run_motors(brick, 100)
    time.sleep(0.3)
    assert brick.get_output_state(nxt.motor.Port.A)[7] > 30, "the wheel turns"
    run_motors(brick, 0)
    brick.close()
    assert brick_process.poll() is None, "the twin still runs"


@pytest.mark.parametrize("keep", [False, True], ids=["reset", "kept"])
def test_a_new_session_finds_the_robot_on_its_stand_unless_kept(keep):
    server = Twin(TwinSettings(port=0, latency=0.001, jitter=0.0, keep_robot=keep)).start()
    try:
        first = connect(server)
        run_motors(first, 100)  # the stand lets go at the first motor command
        time.sleep(0.4)
        assert first.get_output_state(nxt.motor.Port.A)[7] > 45
        first.close()
        time.sleep(0.1)  # the first session ends
        second = connect(server)
        tacho = second.get_output_state(nxt.motor.Port.A)[7]
        power = second.get_output_state(nxt.motor.Port.A)[1]
        second.close()
        if keep:
            assert tacho > 45 and power == 100 and server.plant.release_time is not None
        else:
            assert tacho == 0 and power == 0 and server.plant.release_time is None
    finally:
        server.stop()


def test_stopped_while_clients_talk_it_exits_cleanly(twin_process):
    brick, port = twin_process
    clients = [socket.create_connection(("127.0.0.1", port)) for _ in range(5)]
    for client in clients:
        client.sendall(BATTERY * 40)  # replies pending while it stops
    time.sleep(0.05)
    brick.send_signal(signal.SIGINT)
    _, stderr = brick.communicate(timeout=30)
    assert brick.returncode == 0 and stderr == "", stderr
    for client in clients:
        client.close()


# --- the on-brick watchdog: compiled, uploaded and started through nxt-python, run only then ------

def power(server):
    with server.plant.lock:
        return dict(server.plant.power)


def test_nbc_compiles_the_source_into_the_shipped_program(tmp_path):
    """The .rxe the package ships is its source compiled (nbc; CI installs Debian's nbc)."""
    assert shutil.which("nbc"), "nbc is missing: apt-get install nbc"
    compiled = tmp_path / "watchdog.rxe"
    result = subprocess.run(["nbc", f"-O={compiled}", str(watchdog.SOURCE)], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
    assert compiled.read_bytes() == watchdog.BINARY.read_bytes(), \
        "hil/watchdog.rxe is stale: nbc -O=hil/watchdog.rxe hil/watchdog.nxc"
    assert compiled.read_bytes()[:14] == b"MindstormsNXT\0", "an NXT executable"
    assert watchdog.TIMEOUT == 0.5, "TIMEOUT_MS as the source defines it"


def test_the_command_uploads_and_starts_it_through_nxt_python(twin):
    code, out, err = cli("hil", "watchdog", "--server-port", twin.port)
    assert code == 0, err
    assert out.strip() == (f"watchdog.rxe uploaded to the brick (socket localhost:{twin.port}) and started: it "
                           f"stops the motors 0.5 s after the last command")
    assert twin.files["watchdog.rxe"] == watchdog.BINARY.read_bytes(), "uploaded byte for byte"
    with connect(twin) as brick:
        assert brick.get_current_program_name() == "watchdog.rxe"
        with pytest.raises(nxt.error.FileExistsError):  # the brick's own rule: a file is not overwritten
            brick.file_open_write("watchdog.rxe", 10)
    code, out, err = cli("hil", "watchdog", "--server-port", twin.port)  # again: replaced, not refused
    assert code == 0 and "(in place of watchdog.rxe, stopped)" in out, err


def test_a_brick_that_is_not_there_is_one_line():
    server = Twin(TwinSettings(port=0))
    port = server.port
    server.stop()  # never served: nothing listens there
    code, _, err = cli("hil", "watchdog", "--server-port", port)
    assert code == 1 and err == f"singletrack: no NXT brick found (socket localhost:{port}); is it on and connected?\n"


def test_the_twin_has_no_watchdog_until_one_is_started(twin):
    """No program, or another program: the motors keep their power; the watchdog started:
    they stop once the heartbeat stops, and a new heartbeat drives them again."""
    with connect(twin) as brick:
        run_motors(brick, 40, 1)
        time.sleep(watchdog.TIMEOUT + 0.3)
        assert power(twin)[0] == 40, "no watchdog by default"
        with brick.open_file("other.rxe", "wb", 4) as file:
            file.write(b"\0\1\2\3")
        brick.start_program("other.rxe")
        assert brick.get_current_program_name() == "other.rxe"
        time.sleep(watchdog.TIMEOUT + 0.3)
        assert power(twin)[0] == 40, "another program watches nothing"
        watchdog.install(brick)
        run_motors(brick, 40, 2)
        for beat in range(3, 23):  # a heartbeat every 50 ms: the motors run on
            time.sleep(0.05)
            run_motors(brick, 40, beat)
        assert power(twin) == {0: 40, 1: 40, 2: 0}
        commanded = time.monotonic()
        assert wait_for(lambda: power(twin)[0] == 0, watchdog.TIMEOUT + 1.0), "stopped after the heartbeat stopped"
        # not at once (the plant's clock, behind the wall's on a loaded machine, may catch up by tens of ms)
        assert time.monotonic() - commanded > watchdog.TIMEOUT / 2
        assert brick.get_output_state(nxt.motor.Port.A)[4] == 0, "its OffEx leaves the turn ratio 0"
        run_motors(brick, 30, 23)
        assert power(twin)[0] == 30, "the next command drives again"
        brick.stop_program()
        with pytest.raises(nxt.error.NoActiveProgramError):
            brick.get_current_program_name()
        run_motors(brick, 20, 24)
        time.sleep(watchdog.TIMEOUT + 0.3)
        assert power(twin)[0] == 20, "stopped, the watchdog watches no more"
        run_motors(brick, 0, 25)


def test_the_program_survives_a_new_session_the_robot_does_not(twin):
    with connect(twin) as brick:
        watchdog.install(brick)
        run_motors(brick, 50, 1)
    with connect(twin) as brick:  # a new session: the robot back on its stand, the program runs on
        assert brick.get_current_program_name() == "watchdog.rxe"
        assert brick.get_output_state(nxt.motor.Port.A)[7] == 0
        run_motors(brick, 50, 2)
        assert wait_for(lambda: power(twin)[0] == 0, watchdog.TIMEOUT + 1.0)
