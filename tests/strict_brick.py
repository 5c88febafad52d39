"""A second simulated brick, not our twin: it serves the way nxt-python's ``nxt-server`` and
the NXT firmware do, so the adapter cannot lean on what only our twin forgives.

- One client at a time; each ``recv`` is ONE telegram (nxt-server hands each read to the
  brick as one USB message and the firmware takes the first telegram of it): whatever TCP
  joined behind it is lost, and counted in ``joined``.
- Every telegram costs ``per_telegram`` seconds before the next read (a reply or not), as a
  server waiting on the brick's link does.
- The LEGO firmware's rules: output ports 0-2 and 0xFF (all); with ``enhanced`` (the
  NBC/NXC enhanced firmware) also 3-6 (A+B, A+C, B+C, A+B+C); an out-of-range value answers
  0xC0, an unknown opcode 0xBE; no watchdog (a real brick keeps its last power).

Written from LEGO's direct-command documentation and the firmware's command handler, not
from ``hil/twin.py``; the physics behind it is the twin's plant (the robot's FMUs).
Run as a script (``python tests/strict_brick.py --port 0 ...``) it prints its port, serves
until SIGINT or SIGTERM, then writes ``--history``.
"""

import argparse
import collections
import json
import signal
import socket
import struct
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hil.twin import Plant, TwinSettings  # noqa: E402 (the source tree, put first above)

OUT_OF_RANGE, UNKNOWN = 0xC0, 0xBE
#: output port byte -> the ports it sets (3-6 only on the enhanced firmware)
LEGO_PORTS = {0: (0,), 1: (1,), 2: (2,), 0xFF: (0, 1, 2)}
ENHANCED_PORTS = {**LEGO_PORTS, 3: (0, 1), 4: (0, 2), 5: (1, 2), 6: (0, 1, 2)}
#: opcode -> the telegram's length (type and opcode included)
SIZES = {0x03: 6, 0x04: 12, 0x05: 5, 0x06: 3, 0x07: 3, 0x0A: 4, 0x0B: 2, 0x0D: 2, 0x88: 2, 0x9B: 2}


class StrictBrick:
    """The server and its brick; ``telegrams`` lists (opcode, arguments) as handled."""

    def __init__(self, per_telegram=0.012, enhanced=True, phi0=0.0, link="usb", port=0):
        self.per_telegram = per_telegram
        self.ports = ENHANCED_PORTS if enhanced else LEGO_PORTS
        self.link = link
        self.plant = Plant(TwinSettings(port=port, phi0=phi0, latency=0.0))  # a Plant runs no program
        self.server = socket.create_server(("127.0.0.1", port))
        self.port = self.server.getsockname()[1]
        self.telegrams = collections.deque(maxlen=100_000)
        self.joined = 0  # reads that carried more than their first telegram (the rest lost)
        self.input_modes = {}  # sensor port -> (type, mode)

    def start(self):
        self.plant.start()
        threading.Thread(target=self._serve, daemon=True).start()
        return self

    def stop(self):
        self.server.close()
        self.plant.stop()

    def power(self):
        with self.plant.lock:
            return dict(self.plant.power)

    def _serve(self):
        while True:
            try:
                channel, _ = self.server.accept()
            except OSError:
                return
            with channel:
                try:
                    self._talk(channel)
                except OSError:
                    pass  # the client went away: serve the next one

    def _talk(self, channel):
        while True:
            data = channel.recv(1024)
            if not data or data[0] == 0x99:
                return
            if data[0] == 0x98:
                channel.send(self.link.encode("ascii"))
                continue
            if data[0] not in (0x00, 0x01, 0x80, 0x81):
                return  # nxt-server: "Bad protocol", the connection closes
            if len(data) > SIZES.get(data[1] if len(data) > 1 else -1, len(data)):
                self.joined += 1
            time.sleep(self.per_telegram)
            reply = self._handle(data)
            if not data[0] & 0x80:
                channel.send(reply)

    def _handle(self, data: bytes) -> bytes:
        """The reply to the first telegram of ``data``: 0x02, opcode, status, payload."""
        opcode = data[1] if len(data) > 1 else 0
        self.telegrams.append((opcode, bytes(data[2:])))
        try:
            with self.plant.lock:
                status, payload = self._answer(opcode, data[2:])
        except (struct.error, IndexError):
            status, payload = 0xBF, b""  # a telegram cut short
        return bytes((0x02, opcode, status)) + payload

    def _answer(self, opcode, args):
        plant = self.plant
        if opcode == 0x04:  # set output state
            port, power = struct.unpack_from("<Bb", args)
            if port not in self.ports:
                return OUT_OF_RANGE, b""
            for each in self.ports[port]:
                plant.power[each] = power
            if power and plant.release_time is None:  # the hand lets go as the robot balances
                plant.release_time = plant.time
            return 0, b""
        if opcode == 0x06:  # get output state
            port = args[0]
            if port > 2:
                return OUT_OF_RANGE, bytes(22)
            tacho = plant.tacho(port)
            return 0, struct.pack("<BbBBbBIiii", port, plant.power[port], 0x03, 0, 0, 0x20, 0, tacho, tacho, tacho)
        if opcode == 0x05:  # set input mode
            if args[0] > 3:
                return OUT_OF_RANGE, b""
            self.input_modes[args[0]] = (args[1], args[2])
            return 0, b""
        if opcode == 0x07:  # get input values: the gyro on sensor port 1, the others open
            port = args[0]
            if port > 3:
                return OUT_OF_RANGE, bytes(13)
            kind, mode = self.input_modes.get(port, (0, 0))
            raw = plant.value("gyro", "counts") if port == 0 else 1023
            return 0, struct.pack("<B??BBHHhh", port, True, False, kind, mode, raw, raw, raw, raw)
        if opcode == 0x0A:  # reset motor position
            if args[0] > 2:
                return OUT_OF_RANGE, b""
            plant.tacho_zero[args[0]] += plant.tacho(args[0])
            return 0, b""
        if opcode == 0x0B:  # battery level, mV
            return 0, struct.pack("<H", int(1000 * plant.battery_voltage()))
        if opcode == 0x03:  # play tone: frequency (Hz), duration (ms)
            struct.unpack_from("<HH", args)
            return 0, b""
        if opcode == 0x0D:  # keep alive: the sleep timeout, ms
            return 0, struct.pack("<I", 600_000)
        if opcode == 0x88:  # versions: protocol 1.124, firmware 1.31
            return 0, bytes((124, 1, 31, 1))
        if opcode == 0x9B:  # device info
            return 0, b"NXT-strict".ljust(15, b"\0") + bytes((0, 0x16, 0x53, 9, 9, 9, 0)) + bytes(4) + \
                struct.pack("<I", 30_000)
        return UNKNOWN, b""

    def counts(self) -> dict:
        """Telegrams handled by kind ("04:03": set output state, port A+B), their total, the joined reads."""
        kinds = collections.Counter(f"{opcode:02x}" + (f":{args[0]:02x}" if opcode == 0x04 else "")
                                    for opcode, args in list(self.telegrams))
        return {"telegrams": sum(kinds.values()), "joined": self.joined, "kinds": dict(kinds)}

def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=0)
    parser.add_argument("--per-telegram", type=float, default=0.012)
    parser.add_argument("--lego-firmware", action="store_true", help="ports 0-2 and 0xFF only")
    parser.add_argument("--phi0", type=float, default=0.0)
    parser.add_argument("--history", type=Path)
    parser.add_argument("--counts", type=Path, help="JSON: the telegrams handled, by kind")
    args = parser.parse_args()
    brick = StrictBrick(args.per_telegram, not args.lego_firmware, args.phi0, port=args.port).start()
    stopped = threading.Event()
    for each in (signal.SIGINT, signal.SIGTERM):
        signal.signal(each, lambda *_: stopped.set())
    print(f"strict brick on 127.0.0.1:{brick.port}", flush=True)
    while not stopped.wait(0.2):
        pass
    brick.stop()
    if args.history:
        brick.plant.write_history(args.history)
    if args.counts:
        args.counts.write_text(json.dumps(brick.counts()))


if __name__ == "__main__":
    main()
