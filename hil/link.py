"""The link to the brick: a HIL cycle's telegrams, right for any conforming server and brick.

The NXT's firmware and nxt-python's ``nxt-server`` take one telegram per message: a server
that reads its socket once per telegram loses a request that TCP joined to the command
before it. Over a socket the link therefore first asks whether the server splits what it
reads (a command without reply and a request in one write: the reply comes, or the request
was lost); if it does not, every telegram asks for its reply, so one telegram is in flight
at a time (lock-step). USB and Bluetooth carry one telegram per message: commands go
without reply there.

A cycle sends the fewest telegrams: both wheel motors (ports A and B) in one command
(the enhanced firmware's port pair A+B, or the firmware's "all ports" when the drive motor
gets the same power; else one each), the drive motor (port C) only when its power changes;
then it reads the tacho and, last and so the freshest, the gyro. The cycle's time is
measured at the start; :meth:`Link.budget_problem` refuses a step it does not fit.

Every motor command carries a heartbeat in its turn ratio (a count from 1 to
HEARTBEATS, new each cycle; without speed regulation the firmware stores it and uses it
for nothing): the on-brick watchdog (``hil/watchdog.nxc``) stops the motors when port A's
stops changing, at no cost in telegrams. :meth:`Link.watchdog_problem` says when the
watchdog does not run.

Every backend is bounded by the link's ``timeout``: the socket's own timeout, USB transfers
with pyusb's timeout argument (nxt-python leaves pyusb's default, 1 s), Bluetooth on
Python's own RFCOMM socket to the brick's address (no discovery scan; PyBluez, which
nxt-python wants, does not install on Python 3.11) with a socket timeout.
"""

import socket
import statistics
import struct
import time

from nxt.telegram import Opcode, Telegram

from .protocol import ADC_MAX, ALL_PORTS, BATTERY_LEVEL, KEEP_ALIVE, WATCHDOG

A, B, C = 0, 1, 2  # output ports
PORTS_AB = 3  # set output state: the enhanced firmware's pair A+B (LEGO's refuses it)
ON_BRAKE, IDLE_REGULATION, RUNNING = 0x03, 0x00, 0x20  # motor on with brake, no speed regulation
FLOAT, IDLE = 0x00, 0x00  # motor off, no brake, run state idle: the windings open, the motor coasts
ANGLE, RAW = 0x04, 0x00  # the gyro's sensor type (analog, angle) and mode (raw counts)
RFCOMM_CHANNEL = 1  # the NXT's serial port profile
BLUETOOTH_CONNECT = 10.0  # s: paging a brick takes seconds; every call after it has the link's timeout
RESERVE = 0.2  # share of a step the cycle's telegrams leave to the master and the jitter
MEASURED_CYCLES = 5  # cycles timed at the start (motors at 0)
HEARTBEATS = 100  # the heartbeat counts 1..100 in the turn ratio (-100..100); 0 is the watchdog's own stop


class BrickMissing(Exception):
    """No brick where the settings point; the message says where and what to check."""


def connect(backend: str, timeout: float, where: str, *, server_host="localhost", server_port=2727, name="",
            bluetooth_address=""):
    """An nxt-python Brick over ``backend`` (socket, usb, bluetooth; ``where`` names it in
    messages), every call bounded by ``timeout`` s."""
    import nxt.locator
    if backend == "bluetooth":
        return RFCOMMSock(bluetooth_address, timeout).connect()
    options = {"backends": [backend], "config": None, **({"name": name} if name else {})}
    if backend == "socket":
        options.update(server_host=server_host, server_port=server_port)
    try:
        brick = nxt.locator.find(**options)
    except nxt.locator.BrickNotFoundError:
        raise BrickMissing(f"no NXT brick found ({where}); is it on and connected?") from None
    except Exception as error:  # noqa: BLE001 (pyusb's, without libusb, is no nxt-python error)
        if type(error).__name__ != "NoBackendError":
            raise
        raise BrickMissing("the USB backend finds no libusb (pyusb: No backend available); install it "
                           "(Debian: apt install libusb-1.0-0) and pyusb (pip install pyusb)") from None
    if backend == "usb":
        brick._sock = BoundedUSBSock(brick._sock, timeout)
    return brick


def gyro_counts(raw: int, reversed_: bool) -> int:
    """The gyro's counts as the controller takes them: mirrored in the ADC's range when the
    gyro is mounted the other way round (NXTRobot's ``gyro_reversed``)."""
    return ADC_MAX - raw if reversed_ else raw


def where(backend: str, server_host: str, server_port: int, bluetooth_address: str) -> str:
    """The brick's place as messages name it: ``socket localhost:2727``, ``usb``, ``bluetooth 00:16:53:..``."""
    if backend == "socket":
        return f"socket {server_host}:{server_port}"
    return f"bluetooth {bluetooth_address}" if backend == "bluetooth" else backend


class BoundedUSBSock:
    """nxt-python's USB link with every transfer bounded (pyusb's ``timeout``, in ms)."""

    bsize, type = 60, "usb"

    def __init__(self, sock, timeout: float):
        self._usb = sock
        self._epout, self._epin = sock._epout, sock._epin
        self._timeout_ms = max(1, round(1000 * timeout))

    def send(self, data: bytes):
        self._epout.write(data, self._timeout_ms)

    def recv(self) -> bytes:
        return self._epin.read(64, self._timeout_ms).tobytes()

    def close(self):
        self._usb.close()


class RFCOMMSock:
    """The NXT's Bluetooth link on Python's own RFCOMM socket: each telegram behind its
    length (2 bytes, little-endian), as nxt-python's Bluetooth backend frames it."""

    bsize, type = 118, "bluetooth"

    def __init__(self, address: str, timeout: float, stream=None):
        self.address, self.timeout = address, timeout
        self._sock = stream  # an already connected stream (tests); else connect() opens one

    def connect(self):
        import nxt.brick
        if self._sock is None:
            if not self.address:
                raise BrickMissing("the Bluetooth backend needs the brick's address: set bluetooth_address "
                                   "(bluetoothctl devices lists the paired ones, 00:16:53:...)")
            if not hasattr(socket, "AF_BLUETOOTH"):
                raise BrickMissing("this Python has no Bluetooth sockets (built without libbluetooth); use "
                                   "Debian's python3, or rebuild it after apt install libbluetooth-dev")
            channel = socket.socket(socket.AF_BLUETOOTH, socket.SOCK_STREAM, socket.BTPROTO_RFCOMM)
            channel.settimeout(max(self.timeout, BLUETOOTH_CONNECT))
            try:
                channel.connect((self.address, RFCOMM_CHANNEL))
            except OSError as error:
                channel.close()
                raise BrickMissing(f"no NXT brick answers at Bluetooth address {self.address} "
                                   f"({error.strerror or error}); is it on, paired and in range?") from None
            self._sock = channel
        self._sock.settimeout(self.timeout)
        return nxt.brick.Brick(self)

    def send(self, data: bytes):
        self._sock.sendall(struct.pack("<H", len(data)) + data)

    def recv(self) -> bytes:
        (size,) = struct.unpack("<H", self._exactly(2))
        return self._exactly(size)

    def _exactly(self, size: int) -> bytes:
        data = b""
        while len(data) < size:
            more = self._sock.recv(size - len(data))
            if not more:
                raise ConnectionResetError("the brick closed the Bluetooth link")
            data += more
        return data

    def close(self):
        if self._sock is not None:
            self._sock.close()
            self._sock = None


def server_splits_reads(raw: socket.socket, timeout: float) -> bool:
    """Whether the server behind ``raw`` answers a request sent in one write after a command
    without reply (a keep-alive). A server that takes one telegram per read never answers;
    one slower than ``timeout`` gets a second ``timeout``, so no late reply is left behind."""
    raw.sendall(bytes((0x80, KEEP_ALIVE, 0x00, BATTERY_LEVEL)))
    for _ in range(2):
        try:
            return raw.recv(1024)[:2] == bytes((0x02, BATTERY_LEVEL))
        except TimeoutError:
            continue
    return False


class Link:
    """A connected nxt-python brick, driven by the fewest telegrams a cycle needs."""

    def __init__(self, brick):
        self.brick = brick
        self.lock_step = True  # every telegram waits for its reply (safe with any server)
        self.pairs = False  # the firmware takes A+B in one command (see :meth:`start`)
        self._drive_power = None  # the power port C has, once sent
        self._heartbeat = 0  # the turn ratio the cycle's motor commands carry (1..HEARTBEATS)
        self.coast = False  # power 0 lets the motors float (the free swing) instead of braking them
        self.cycle_time = 0.0  # s: a cycle's telegrams (median at the start)
        self.read_time = 0.0  # s: its two reads

    def describe(self) -> str:
        """How this link sends a cycle, for the log."""
        wheels = "A+B in one command" if self.pairs else "A and B one each"
        mode = "every telegram answered (one in flight)" if self.lock_step else "commands without reply"
        return f"{wheels}, {mode}; a cycle {1000 * self.cycle_time:.1f} ms measured"

    # --- the telegrams --------------------------------------------------------

    def _command(self, opcode, payload: bytes, reply: bool | None = None):
        """Send a command (with reply in lock-step, or when ``reply`` asks); an error status raises."""
        reply = self.lock_step if reply is None else reply
        telegram = Telegram(opcode, reply_req=reply)
        telegram.add_bytes(payload)
        if reply:
            self.brick._cmd(telegram)
        else:
            self.brick._cmd_noreply(telegram)

    def _power(self, port: int, power: int, reply: bool | None = None):
        mode, state = (FLOAT, IDLE) if self.coast and power == 0 else (ON_BRAKE, RUNNING)
        self._command(Opcode.DIRECT_SET_OUT_STATE, struct.pack("<BbBBbBI", port, power, mode, IDLE_REGULATION,
                                                               self._heartbeat, state, 0), reply)

    def _beat(self):
        """A new heartbeat for the cycle's motor commands."""
        self._heartbeat = self._heartbeat % HEARTBEATS + 1

    def start(self, timeout: float):
        """Learn how to talk to this server and brick: whether a socket's server splits its
        reads (else lock-step stays), whether the firmware takes A+B in one command (asked
        with power 0: LEGO's answers "out-of-range value")."""
        import nxt.error
        if self.brick._sock.type.startswith("ip"):  # nxt-python's socket backend: "ip" and the link
            raw = self.brick._sock._sock
            raw.settimeout(timeout)
            raw.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.lock_step = not server_splits_reads(raw, timeout)
        else:  # USB and Bluetooth: one telegram per message
            self.lock_step = False
        try:
            self._power(PORTS_AB, 0, reply=True)
            self.pairs = True
        except nxt.error.ProtocolError:
            self.pairs = False

    def wheel_telegrams(self, wheel_power: int, drive_power: int) -> list:
        """(port, power) of the commands that give A and B ``wheel_power`` and C ``drive_power``."""
        if wheel_power == drive_power:
            return [(ALL_PORTS, wheel_power)]
        sends = [(PORTS_AB, wheel_power)] if self.pairs else [(A, wheel_power), (B, wheel_power)]
        return sends + ([(C, drive_power)] if drive_power != self._drive_power else [])

    def drive(self, wheel_power: int, drive_power: int):
        """Set the motors' powers, with the fewest telegrams (and a new heartbeat)."""
        self._beat()
        for port, power in self.wheel_telegrams(wheel_power, drive_power):
            self._power(port, power)
            if port in (ALL_PORTS, C):
                self._drive_power = power

    def run_alone(self, port: int, power: int):
        """One motor (port A, B or C) at ``power``, the others as they were, with a new heartbeat."""
        self._beat()
        self._power(port, power)
        if port == C:
            self._drive_power = power

    def tacho(self, port: int) -> int:
        """The tacho count of motor ``port`` (A, B or C), degrees."""
        import nxt.motor
        return int(self.brick.get_output_state(nxt.motor.Port(port))[7])

    def tone(self, frequency: int, milliseconds: int):
        """A tone from the brick's speaker (Hz, ms)."""
        self._command(Opcode.DIRECT_PLAY_TONE, struct.pack("<HH", frequency, milliseconds))

    def set_gyro_mode(self, port: int):
        self._command(Opcode.DIRECT_SET_IN_MODE, bytes((port, ANGLE, RAW)))

    def reset_tacho(self):
        self._command(Opcode.DIRECT_RESET_POSITION, bytes((A, 0)), reply=True)

    def battery(self) -> float:
        """The battery's voltage, V."""
        return self.brick.get_battery_level() / 1000.0

    def read(self, gyro_port: int) -> tuple[int, int, float]:
        """(tacho count of A, raw gyro counts, perf_counter time of the gyro's request): the
        direct calls, never nxt-python's sleeping ones."""
        import nxt.sensor
        tacho = self.tacho(A)
        requested = time.perf_counter()
        gyro = self.brick.get_input_values(nxt.sensor.Port(gyro_port))[5]
        return tacho, int(gyro), requested

    def watchdog_problem(self, where: str) -> str | None:
        """Why the motors may not run: the on-brick watchdog does not (None: it runs)."""
        import nxt.error
        try:
            name = self.brick.get_current_program_name()
        except nxt.error.DirectProtocolError as error:  # no program runs, or a brick that cannot say
            name, running = None, f"the brick says: {error}"
        else:
            running = f"it runs {name}"
        if name == WATCHDOG:
            return None
        return (f"the watchdog does not run on the brick ({running}), so a lost link would leave the motors at "
                f"their last power; start it with `singletrack hil watchdog` (the connection options as for the "
                f"run), or set {where}.require_watchdog=false to drive without it")

    # --- the timing budget ------------------------------------------------------

    def measure(self, gyro_port: int) -> tuple[int, int, float]:
        """Time MEASURED_CYCLES cycles (the drive motor's power unchanged) with every motor at
        0; the last reading."""
        self.drive(0, 0)
        cycles, reads = [], []
        for _ in range(MEASURED_CYCLES):
            started = time.perf_counter()
            self._beat()
            for port, _ in self.wheel_telegrams(1, 0):  # a cycle's commands, at power 0
                self._power(port, 0)
            reading = time.perf_counter()
            last = self.read(gyro_port)
            ended = time.perf_counter()
            cycles.append(ended - started)
            reads.append(ended - reading)
        self.cycle_time, self.read_time = statistics.median(cycles), statistics.median(reads)
        return last

    def budget_problem(self, step: float, where: str) -> str | None:
        """Why a step of ``step`` s is too short for the measured cycle (None: it fits)."""
        usable = (1.0 - RESERVE) * step
        if self.cycle_time <= usable:
            return None
        telegrams = len(self.wheel_telegrams(1, self._drive_power)) + 2
        return (f"a cycle's {telegrams} telegrams take {1000 * self.cycle_time:.0f} ms on this link (measured at "
                f"the start), more than the {1000 * usable:.0f} ms a {step:g} s step leaves them; use a step of at "
                f"least {self.cycle_time / (1.0 - RESERVE):.3g} s (experiment.step), a faster link, or "
                f"{where}.check_period=false to run late")
