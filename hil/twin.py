"""A simulated NXT brick: the robot's physics behind the protocol nxt-python speaks.

It serves nxt-server's socket protocol on 127.0.0.1 (raw NXT telegrams; 0x98 asks the link
type, 0x99 closes), so the real nxt-python client connects to it unchanged
(``nxt.locator.find(backends=["socket"], server_port=...)``). Each client has its own thread
and is closed after ``idle_timeout`` s of silence; telegrams TCP joins in one read are each
answered, one it cuts is completed by the next read; a client that resets or vanishes ends
only its own session. A new session finds the robot back on its stand unless ``keep_robot``. Behind it the
plant FMUs run in real time, and each telegram is handled on the robot as it was when the telegram
arrived (on Linux, by the kernel's stamp), however late a busy machine lets the brick read it, as a
brick with its own processor would: the reaction-wheel body, the two wheel motors on ports A and
B (geared together: the mean of their powers drives them), the HiTechnic gyro on sensor
port 1 (analog, raw counts) and the wheel motor's tachometer: B's tacho counts as A's, its
shaft back-driven through the gears (``b_reversed``: B mounted mirrored, its power and its
tacho the other way round, so A and B at the same power fight). Port C is the drive motor
with the rear wheel lifted on the stand: a simple unloaded motor, at once at the thesis's
measured no-load speed for its voltage (eq. 42), which its tacho counts, drawing current.
Power p on a motor is the voltage p/100 of the battery's, which sags with the current drawn.
For identification it plays the thesis's experiments: the robot hanging upside down from
its frame (``hanging``: no ground, the lean from pi), its body clamped on the stand
throughout (``clamped``: the motor curves), and a robot unlike our defaults (``parameters``:
any of the plant FMUs' parameters, ``{"body.J_B": 0.046}``).

Direct commands: set/get output state, set input mode, get input values, reset motor
position, battery level, keep alive, play tone (each kept in ``tones``), start/stop program,
current program; system:
device info, versions, open write, write, close, delete (the brick's files, in memory, kept
across sessions as a brick's flash keeps them). There is no watchdog unless one is uploaded
and started: the program ``hil/watchdog.rxe`` started runs its behaviour
(:class:`WatchdogProgram`); any other program runs nothing. Anything
else is answered with the NXT's status 0xBE (unknown opcode); a short telegram with 0xBF
(insane packet); a port out of range with 0xF0 (bad input or output); from ``sensor_fault_at``
on, sensor reads with 0xDD (communication bus error).
"""

import collections
import math
import random
from pathlib import Path
import select
import socket
import struct
import sys
import threading
import time
from dataclasses import dataclass, field

from cosim.errors import UserError
from cosim.execution import Execution
from cosim.scenario import load_scenario
from cosim.system import build_system
from fmus.build import fmu_path
from fmus.robot import ENCODER_COUNTS, GYRO, MEASURED_MOTOR, WHEEL_MOTORS

from . import watchdog
from .link import gyro_counts
from .protocol import (ALL_PORTS, BAD_PORT, BATTERY_LEVEL, BRAKE, BUS_ERROR, CLOSE, CURRENT_PROGRAM, DEVICE_INFO,
                       FILE_BUSY, FILE_CLOSE, FILE_DELETE, FILE_EXISTS, FILE_NOT_FOUND, FILE_WRITE, FILENAME, GET_INPUT_VALUES,
                       GET_OUTPUT_STATE, ILLEGAL_HANDLE, INSANE_PACKET, KEEP_ALIVE, LINK_TYPE, MAX_POWER, NO_PROGRAM,
                       OPEN_WRITE, OUT_OF_RANGE, PLAY_TONE, RESET_POSITION, SET_INPUT_MODE, SET_OUTPUT_STATE,
                       START_PROGRAM, STOP_PROGRAM, TYPES, UNKNOWN_OPCODE, UNPLUGGED_COUNTS, VERSIONS, split_telegrams,
                       volts_for)

STEP = 1e-3  # s, the plant's step
HISTORY_EVERY = 10  # plant steps between two entries of the true lean's history
CATCH_UP = 100  # plant steps a request may take to bring a lagging plant to its arrival: a busy machine's
# scheduling gaps (tens of ms) are made up, so a command acts and a read samples when it arrives, at
# about 0.2 ms a step of reply (with 20, one identification beside a busy test came out 7 % off in J_W)
#: Linux's SO_TIMESTAMPNS (Python's socket module lacks the name): the kernel stamps each read with
#: the moment its data arrived, which a busy machine may let us read tens of ms later (accepted
#: clients inherit it from the listening socket)
SO_TIMESTAMPNS = 35 if sys.platform == "linux" else None
MAX_WAIT = 0.5  # s a telegram may have waited to be read, as its stamp says (more: the wall clock was set)
END = object()  # a session's end, in place of a reply
LATENCY = {"usb": 0.012, "bluetooth": 0.030}  # s per request, typical: USB 10-20 ms, Bluetooth about 30 ms


@dataclass
class TwinSettings:
    port: int = 2727
    link: str = "usb"  # what 0x98 answers; nxt-python reports the link as "ip" + this
    latency: float | None = None  # s per request; None: the link's typical LATENCY
    jitter: float = 0.003  # s, uniform on top
    drop_at: float | None = None  # s after a session's first request: the link goes dead
    sensor_fault_at: float | None = None  # s after a session's first request: sensor reads fail (status 0xDD)
    release_at: float | None = None  # s after the first request the stand lets go; None: at the
    # first motor command, as a hand lets go when the robot starts balancing
    phi0: float = 0.0  # rad, the lean on the stand (hanging: from straight down)
    hanging: bool = False  # the robot hangs upside down from its frame: no ground, the lean from pi
    clamped: bool = False  # the body held on its stand throughout (the motor curves); the wheel spins
    parameters: dict = field(default_factory=dict)  # {"body.J_B": 0.046, ...}: a robot unlike our defaults
    battery: float = 8.2  # V, unloaded
    internal_resistance: float = 0.5  # Ohm: the battery's sag per ampere
    gyro_offset: float = GYRO["offset"]
    gyro_noise: float = GYRO["noise_std"]
    gyro_drift: float = GYRO["bias_random_walk"]
    gyro_reversed: bool = False  # the gyro mounted the other way round: its counts mirrored (1023 - counts)
    b_reversed: bool = False  # wheel motor B mounted mirrored to A: they fight at the same power
    seed: int = 1
    idle_timeout: float = 10.0  # s of silence after which a client is closed
    keep_robot: bool = False  # a new session finds the robot as the last one left it (else: reset)

    def __post_init__(self):
        if self.latency is None:
            self.latency = LATENCY[self.link]


class Plant:
    """The robot's FMUs on the master's execution, advanced with the wall clock by a thread
    and by each of the brick's commands and reads (:meth:`catch_up`):
    the reaction-wheel body, the wheel motors, the gyro and the tacho, connected as in
    ``scenarios/params/robot.yaml``; the brick's commands set the motors' voltage. While
    ``request_waiting()`` says a request has arrived and is not yet read, the thread holds the
    plant where it is, so the request meets the robot as it was when it arrived."""

    def __init__(self, settings: TwinSettings, request_waiting=lambda: False):
        self.settings = settings
        self.request_waiting = request_waiting
        self.lock = threading.Lock()
        self.history = collections.deque(maxlen=200_000)  # (time, phi_B, on_ground) every 10 ms
        system = build_system(load_scenario(_plant_scenario(settings)))
        self.execution = Execution(system, observers=[self]).initialize()
        self.power = {0: 0, 1: 0, 2: 0}  # ports A, B, C: -100..100
        self.turn_ratio = {0: 0, 1: 0, 2: 0}  # as the last command set it (the adapter's heartbeat)
        self.floating = {0: False, 1: False, 2: False}  # power 0 without brake: the windings open
        self.back_emf = float(self.value("motor", "k_e"))  # V s/rad, the wheel motors' (geared 1:1)
        self.watchdog = None  # the WatchdogProgram, while the brick runs it
        self.tacho_zero = {0: 0, 1: 0, 2: 0}
        self.b_sign = -1 if settings.b_reversed else 1  # which way B turns the wheel, and counts it
        self.drive_angle = 0.0  # rad the drive motor (port C) turned
        self.release_time = None  # plant time of the release: set at the client's first request
        self.touched = False  # a motor ran or the stand let go: a new session gets a fresh plant
        self.current = 0.0
        self.failure = None  # why the plant stopped, if it did: the link then goes dead
        self._stop = threading.Event()
        self._started = time.perf_counter()  # the wall clock's moment of the plant's time 0 (from start)
        self._thread = threading.Thread(target=self._run, name="twin-plant", daemon=True)

    @property
    def time(self) -> float:
        return self.execution.time

    def value(self, component: str, variable: str):
        return self.execution.value(component, variable)

    def record(self, row):
        """The execution's recorded rows (every 10 ms): the true lean."""
        self.history.append(tuple(row))

    def start(self):
        self._thread.start()

    def stop(self):
        self._stop.set()
        if self._thread.ident is not None:  # started
            self._thread.join(timeout=2)
        self.execution.close()

    def write_history(self, path):
        """The true lean since the start (every 10 ms), the release time and the last motor powers."""
        with self.lock:
            rows, release, powers = list(self.history), self.release_time, [self.power[p] for p in (0, 1, 2)]
        lines = ["time,phi_B,on_ground,released,power_A,power_B,power_C"]
        for t, phi, ground in rows:
            released = int(release is not None and t >= release)
            lines.append(f"{t!r},{phi!r},{int(ground)},{released}," + ",".join(map(str, powers)))
        Path(path).write_text("\n".join(lines) + "\n")

    def battery_voltage(self):
        return self.settings.battery - self.settings.internal_resistance * abs(self.current)

    def _run(self):
        self._started = time.perf_counter()
        while not self._stop.is_set() and not self.failure:
            if self.request_waiting():  # its session catches the plant up to its arrival
                time.sleep(STEP / 5)
                continue
            behind = time.perf_counter() - self._started - self.time
            if behind < STEP:
                time.sleep(STEP - behind)
                continue
            with self.lock:  # a step at a time: the brick's requests wait for one step at most
                self.catch_up(steps=1)

    def catch_up(self, steps, until=None):
        """Advance the plant towards the perf_counter moment ``until`` (None: now) by at most
        ``steps`` steps (the caller holds the lock). The brick's commands and reads call it
        with their arrival, so each meets the robot as it was then when a busy machine held the
        plant's thread back, at a bounded cost to the reply."""
        try:
            for _ in range(steps):
                moment = time.perf_counter() if until is None else until
                if self.failure or moment - self._started - self.time < STEP:
                    return
                self._step()
        except Exception as error:  # noqa: BLE001 (the brick goes silent, as a crashed one does)
            self.failure = str(error)
            print(f"singletrack twin: the plant stopped at t={self.time:g} s: {error}", file=sys.stderr)

    def _step(self):
        """The brick's part of a plant step (its program, stand, motor voltage, current drawn),
        then the execution's macro step."""
        execution = self.execution
        if self.watchdog is not None:
            self.watchdog.poll(self)
        if self.release_time is not None and self.time >= self.release_time and self.value("body", "held") \
                and not self.settings.clamped:
            execution.set("body", {"held": False})
            self.touched = True
        battery = self.battery_voltage()
        if self.floating[0] and self.floating[1]:  # open windings carry no current: their voltage is the back-EMF
            execution.set("motor", {"U": self.back_emf * self.value("body", "omega_rel")})
        else:
            execution.set("motor", {"U": volts_for((self.power[0] + self.b_sign * self.power[1]) / 2, battery)})
        self.drive_angle += _no_load_speed(volts_for(self.power[2], battery)) * STEP
        self.current = 2 * abs(self.value("motor", "i")) + 0.05 * abs(self.power[2])
        execution.set("gyro", {"load": self.current})
        execution.step()

    def tacho(self, port):
        if port == 2:
            count = round(self.drive_angle * ENCODER_COUNTS / (2 * math.pi))
        else:
            count = self.value("encoder", "count") * (self.b_sign if port == 1 else 1)
        return count - self.tacho_zero[port]


def _no_load_speed(volts: float) -> float:
    """rad/s of an NXT motor with nothing to turn, at ``volts``: eq. 42, s1 |U| - s0, none below."""
    speed = max(0.0, MEASURED_MOTOR["s1"] * abs(volts) - MEASURED_MOTOR["s0"])
    return math.copysign(speed, volts)


class WatchdogProgram:
    """``hil/watchdog.nxc`` as the brick runs it, line for line: port A's turn ratio watched
    (every plant step, where the program looks every few ms); unchanged for its TIMEOUT_MS,
    the motors stopped once as its ``OffEx`` stops them (power 0, turn ratio 0)."""

    def __init__(self, plant: Plant):
        self.heartbeat, self.heard, self.stopped = plant.turn_ratio[0], plant.time, False

    def poll(self, plant: Plant):
        if plant.turn_ratio[0] != self.heartbeat:
            self.heartbeat, self.heard, self.stopped = plant.turn_ratio[0], plant.time, False
        elif not self.stopped and plant.time - self.heard > watchdog.TIMEOUT:
            plant.power, plant.turn_ratio = {0: 0, 1: 0, 2: 0}, {0: 0, 1: 0, 2: 0}
            self.heartbeat, self.stopped = 0, True


def _plant_scenario(settings: TwinSettings) -> dict:
    """The plant as a scenario for the master: it runs until the twin stops."""
    components = {
        "motor": {"fmu": str(fmu_path("DCMotor")), "parameters": {"n_motors": WHEEL_MOTORS}},
        "body": {"fmu": str(fmu_path("ReactionWheelBody")), "parameters": {"ground_contact": not settings.hanging},
                 "start": {"phi_B": settings.phi0 + (math.pi if settings.hanging else 0.0),
                           "held": settings.clamped or settings.release_at is None or settings.release_at > 0}},
        "gyro": {"fmu": str(fmu_path("GyroSensor")), "parameters": {
            "offset": settings.gyro_offset, "noise_std": settings.gyro_noise,
            "bias_random_walk": settings.gyro_drift, "seed": settings.seed}},
        "encoder": {"fmu": str(fmu_path("Encoder"))}}
    for name, value in settings.parameters.items():
        component, _, parameter = name.partition(".")
        if component not in components or not parameter:
            raise UserError(f"--set {name}={value}: name a parameter of one of the twin's components, "
                             f"{', '.join(components)}: e.g. --set body.J_B=0.046")
        components[component].setdefault("parameters", {})[parameter] = value
    return {
        "name": "twin",
        "components": components,
        "connections": ["body.omega_rel -> motor.omega", "motor.tau -> body.tau", "body.omega_B -> gyro.omega",
                        "body.phi_rel -> encoder.phi"],
        "experiment": {"stop": 1e9 * STEP, "step": STEP},  # 11 days of plant time
        "algorithm": "jacobi",
        "record": {"variables": ["body.phi_B", "body.on_ground"], "decimation": HISTORY_EVERY},
    }


class Twin:
    """The server: each client in its own thread, closed after ``idle_timeout`` s of silence or
    when it goes away (no client takes another down), each telegram answered the link's
    latency after it arrived, in order, however TCP joins or cuts them. A new session (a client connecting
    while no other is) gets the robot back on its stand, as it was at the start, once the
    last one moved it, unless ``keep_robot``; the brick's files and program stay."""

    def __init__(self, settings: TwinSettings):
        self.settings = settings
        try:
            self.server = socket.create_server(("127.0.0.1", settings.port))
        except OSError as error:
            raise OSError(f"cannot serve on 127.0.0.1:{settings.port}: {error.strerror}; pick another "
                          f"--port") from None
        if SO_TIMESTAMPNS is not None:  # set before a client connects, its first telegram is stamped too
            self.server.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self.port = self.server.getsockname()[1]
        self.plant = Plant(settings, self._request_waiting)
        self.rng = random.Random(settings.seed)
        self.requests = 0
        self.sessions = 0  # clients served since the start
        self._connected_at = None  # perf_counter time of the session's first request
        self.files = {}  # the brick's files: name -> contents
        self._writing = {}  # open write handles: handle -> (name, size, the bytes so far)
        self.program = None  # the running program's file name
        self.tones = []  # (perf_counter time, Hz, ms) of each tone played
        self._clients = {}  # open client socket -> its thread
        self._clients_lock = threading.Lock()  # guards _clients and the plant's replacement
        self._thread = threading.Thread(target=self._serve, name="twin-server", daemon=True)

    def start(self):
        self.plant.start()
        self._thread.start()
        return self

    def stop(self):
        """Stop serving: the listening socket, then every client (their threads end), then the plant."""
        try:
            self.server.shutdown(socket.SHUT_RDWR)  # wakes the accept (closing alone does not)
        except OSError:
            pass  # never listened
        self.server.close()
        if self._thread.ident is not None:  # started
            self._thread.join(timeout=2)
        with self._clients_lock:
            clients = dict(self._clients)
        for client in clients:
            try:
                client.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass  # gone already
        for thread in clients.values():
            thread.join(timeout=2)
        self.plant.stop()

    def write_history(self, path):
        self.plant.write_history(path)

    def _serve(self):
        while True:
            try:
                client, _ = self.server.accept()
            except OSError:  # closed: the twin stops
                return
            thread = threading.Thread(target=self._session, args=(client,), name="twin-client", daemon=True)
            with self._clients_lock:
                others = list(self._clients.values())
            for other in others:  # one that just hung up ends its session first (its thread may lag)
                other.join(timeout=0.2)
            with self._clients_lock:
                if not self._clients:  # a new session
                    self._connected_at = None
                    if self.plant.touched and not self.settings.keep_robot:
                        self._reset_robot()
                self._clients[client] = thread
                self.sessions += 1
            thread.start()

    def _reset_robot(self):
        """The robot back on its stand at the start's lean, its motors and counts at 0."""
        used, self.plant = self.plant, Plant(self.settings, self._request_waiting)
        if used.watchdog is not None:  # the brick's program runs on
            self.plant.watchdog = WatchdogProgram(self.plant)
        self.plant.start()
        used.stop()

    def _request_waiting(self) -> bool:
        """Whether a client's telegram has arrived that its session has not yet read."""
        clients = list(self._clients)  # atomic under the GIL; not the lock, held while _reset_robot stops a plant
        try:
            return bool(clients and select.select(clients, [], [], 0)[0])
        except (OSError, ValueError):  # a client closed meanwhile: its session is ending
            return False

    def _session(self, client):
        try:
            self._talk(client)
        except OSError:
            pass  # reset, vanished, timed out: its session ends, nobody else's
        except Exception as error:  # noqa: BLE001 (a fault of ours: said, and the server serves on)
            print(f"singletrack twin: a client's session ended on {error!r}", file=sys.stderr)
        finally:
            with self._clients_lock:
                self._clients.pop(client, None)
            client.close()

    def _talk(self, client):
        client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        client.settimeout(self.settings.idle_timeout)
        cut = b""  # the start of a telegram TCP cut, completed by the next read
        while client.recv(1, socket.MSG_PEEK):  # b"": the client closed
            with self.plant.lock:  # read under the lock: till then the plant's thread holds still (request_waiting)
                data, arrival = _receive(client)
                requests, cut = split_telegrams(cut + data)
                replies = []
                for request in requests:
                    replies.append(self._reply(request, arrival))
                    if replies[-1] is END:
                        break  # what followed is not handled
            due = arrival  # each reply a link's latency after the one before: the time taken to read is in it
            for reply in replies:
                if reply is END:
                    return
                if reply is not None:
                    telegram, delayed = reply
                    if delayed:
                        due += self.settings.latency + self.rng.uniform(0.0, self.settings.jitter)
                        time.sleep(max(0.0, due - time.perf_counter()))
                    client.sendall(telegram)

    def _reply(self, request: bytes, arrival: float):
        """What the session sends for ``request``: (bytes, whether after the link's latency),
        None for nothing, END when the session ends (the client closes, the link is gone).
        The caller holds the plant's lock."""
        if request == bytes((CLOSE,)):
            return END
        if self._connected_at is None:
            self._connected_at = time.perf_counter()
            if self.settings.release_at is not None:
                self.plant.release_time = self.plant.time + self.settings.release_at
        if self.plant.failure or self.settings.drop_at is not None and \
                time.perf_counter() - self._connected_at >= self.settings.drop_at:
            return END  # the link is gone: no answer, the connection closes
        if request == bytes((LINK_TYPE,)):
            return self.settings.link.encode("ascii"), False
        if request[0] not in TYPES:
            return None  # a byte that starts no telegram
        self.requests += 1
        reply = self.answer(request, arrival)
        return None if reply is None else (reply, True)  # a command without reply costs the client no wait

    def answer(self, request: bytes, arrival: float | None = None) -> bytes | None:
        """The reply telegram to ``request``, handled on the robot as it was at the perf_counter
        moment ``arrival`` (None: now); None when no reply is asked for. The caller holds the
        plant's lock."""
        if len(request) < 2:
            return bytes((0x02, 0x00, INSANE_PACKET))
        kind, opcode, body = request[0], request[1], request[2:]
        wants_reply = not kind & 0x80
        handler = _HANDLERS.get(opcode)
        if handler is None:
            status, payload = UNKNOWN_OPCODE, b""
        else:
            try:
                self.plant.catch_up(CATCH_UP, arrival)
                status, payload = handler(self, body)
            except (struct.error, IndexError):
                status, payload = INSANE_PACKET, b""
        return bytes((0x02, opcode, status)) + payload if wants_reply else None

    # --- the commands -----------------------------------------------------------------

    def _set_output_state(self, body):
        port, power, mode, _, turn_ratio = struct.unpack_from("<BbBBb", body)
        if port not in (0, 1, 2, ALL_PORTS):
            return BAD_PORT, b""
        for each in (0, 1, 2) if port == ALL_PORTS else (port,):
            self.plant.power[each] = max(-MAX_POWER, min(MAX_POWER, power))
            self.plant.turn_ratio[each] = turn_ratio
            self.plant.floating[each] = power == 0 and not mode & BRAKE
        self.plant.touched |= power != 0
        if power and self.plant.release_time is None:  # the robot starts balancing: let go
            self.plant.release_time = self.plant.time
        return 0, b""

    def _get_output_state(self, body):
        port = body[0]
        if port not in (0, 1, 2):
            return BAD_PORT, b""
        tacho = self.plant.tacho(port)
        return 0, struct.pack("<BbBBbBIiii", port, self.plant.power[port], 0x01, 0, self.plant.turn_ratio[port], 0x20,
                              0, tacho, tacho, tacho)

    def _set_input_mode(self, body):
        return (0, b"") if body[0] < 4 else (BAD_PORT, b"")

    def _get_input_values(self, body):
        port = body[0]
        if port >= 4:
            return BAD_PORT, b""
        fault_at = self.settings.sensor_fault_at
        if fault_at is not None and time.perf_counter() - self._connected_at >= fault_at:
            return BUS_ERROR, b""
        raw = UNPLUGGED_COUNTS  # only port 1 has a sensor
        if port == 0:
            raw = gyro_counts(self.plant.value("gyro", "counts"), self.settings.gyro_reversed)
        return 0, struct.pack("<B??BBHHhh", port, True, False, 0x0E if port == 0 else 0x00, 0x00, raw, raw, raw, raw)

    def _reset_position(self, body):
        port, relative = struct.unpack_from("<B?", body)
        if port not in (0, 1, 2):
            return BAD_PORT, b""
        self.plant.tacho_zero[port] += self.plant.tacho(port)
        return 0, b""

    def _battery(self, body):
        return 0, struct.pack("<H", int(1000 * self.plant.battery_voltage()))

    def _keep_alive(self, body):
        return 0, struct.pack("<I", 600000)

    def _play_tone(self, body):
        self.tones.append((time.perf_counter(), *struct.unpack_from("<HH", body)))
        return 0, b""

    def _device_info(self, body):
        name = b"NXT-twin".ljust(15, b"\x00")
        address = bytes((0x00, 0x16, 0x53, 0x00, 0x00, 0x01, 0x00))  # LEGO's OUI, then an unused byte
        return 0, name + address + bytes(4) + struct.pack("<I", 40000)  # 4 signal strengths, free flash

    def _versions(self, body):
        return 0, bytes((124, 1, 31, 1))

    # --- the brick's files and program ------------------------------------------------

    def _open_write(self, body):
        name, (size,) = _filename(body), struct.unpack_from("<I", body, FILENAME)
        if name in self.files or name in (each[0] for each in self._writing.values()):
            return FILE_EXISTS, b"\x00"
        handle = next(h for h in range(256) if h not in self._writing)
        self._writing[handle] = (name, size, bytearray())
        return 0, bytes((handle,))

    def _write(self, body):
        handle, data = body[0], body[1:]
        if handle not in self._writing:
            return ILLEGAL_HANDLE, bytes((handle, 0, 0))
        _, size, written = self._writing[handle]
        data = data[:size - len(written)]
        written += data
        return 0, struct.pack("<BH", handle, len(data))

    def _close(self, body):
        handle = body[0]
        if handle not in self._writing:
            return ILLEGAL_HANDLE, bytes((handle,))
        name, _, written = self._writing.pop(handle)
        self.files[name] = bytes(written)
        return 0, bytes((handle,))

    def _delete(self, body):
        name = _filename(body)
        if name not in self.files:
            return FILE_NOT_FOUND, body[:FILENAME]
        if name == self.program:
            return FILE_BUSY, body[:FILENAME]
        del self.files[name]
        return 0, body[:FILENAME]

    def _start_program(self, body):
        name = _filename(body)
        if name not in self.files:
            return OUT_OF_RANGE, b""  # the firmware's answer to a file it cannot find
        self.program = name  # in place of any other, as the brick's UI does
        self.plant.watchdog = WatchdogProgram(self.plant) if self.files[name] == watchdog.BINARY.read_bytes() else None
        return 0, b""

    def _stop_program(self, body):
        if self.program is None:
            return NO_PROGRAM, b""
        self.program, self.plant.watchdog = None, None
        return 0, b""

    def _current_program(self, body):
        if self.program is None:
            return NO_PROGRAM, bytes(FILENAME)
        return 0, self.program.encode("ascii").ljust(FILENAME, b"\x00")


def _receive(client) -> tuple[bytes, float]:
    """The next bytes from ``client`` and the perf_counter moment they arrived: the kernel's
    stamp where it gives one (SO_TIMESTAMPNS set), else the moment they were read."""
    if SO_TIMESTAMPNS is None:
        return client.recv(1024), time.perf_counter()
    data, ancillary, _, _ = client.recvmsg(1024, socket.CMSG_SPACE(16))
    now, wall = time.perf_counter(), time.time()
    for level, kind, stamp in ancillary:
        if (level, kind) == (socket.SOL_SOCKET, SO_TIMESTAMPNS):
            seconds, nanoseconds = struct.unpack("qq" if len(stamp) == 16 else "ii", stamp)  # 32-bit: 8 bytes
            waited = wall - seconds - nanoseconds * 1e-9  # the stamp is the wall clock's: a clock step moves it
            return data, now - min(max(waited, 0.0), MAX_WAIT)
    return data, now


def _filename(body: bytes) -> str:
    """A telegram's file name: ASCII, ended by a zero."""
    if len(body) < FILENAME:
        raise IndexError("a file name cut short")
    return body[:FILENAME].split(b"\x00")[0].decode("ascii", "replace")


_HANDLERS = {SET_OUTPUT_STATE: Twin._set_output_state, GET_OUTPUT_STATE: Twin._get_output_state,
             SET_INPUT_MODE: Twin._set_input_mode, GET_INPUT_VALUES: Twin._get_input_values,
             RESET_POSITION: Twin._reset_position, BATTERY_LEVEL: Twin._battery, KEEP_ALIVE: Twin._keep_alive,
             PLAY_TONE: Twin._play_tone, DEVICE_INFO: Twin._device_info, VERSIONS: Twin._versions,
             OPEN_WRITE: Twin._open_write, FILE_WRITE: Twin._write, FILE_CLOSE: Twin._close, FILE_DELETE: Twin._delete,
             START_PROGRAM: Twin._start_program, STOP_PROGRAM: Twin._stop_program,
             CURRENT_PROGRAM: Twin._current_program}
