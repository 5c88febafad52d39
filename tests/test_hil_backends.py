"""Every backend bounded (issue 16, item 3): Bluetooth on Python's own RFCOMM socket by address,
framed as the NXT frames it, and USB transfers with pyusb's timeout, under the real nxt-python
Brick. No radio and no USB device here: the Bluetooth peer is a socket pair answering with
the simulated brick's replies; the USB endpoints stand in for pyusb's, timing out as it does."""

import socket
import struct
import threading
import time

import pytest
import usb.core

import cosim
from helpers import cosim_root
from hil.link import BoundedUSBSock, BrickMissing, RFCOMMSock
from hil.twin import Twin, TwinSettings

SCENARIO = cosim_root() / "scenarios" / "hil_balance.yaml"


@pytest.fixture
def replies():
    """The simulated brick's answers (its server not started)."""
    twin = Twin(TwinSettings(port=0, release_at=1e9))
    yield twin.answer
    twin.stop()


def bluetooth_peer(stream, answer, answering=True):
    """A brick on the far side of ``stream``: each telegram behind its 2-byte length; replies
    framed alike and sent in two pieces, as a radio link may deliver them."""
    def serve():
        with stream:
            while True:
                head = stream.recv(2)
                if len(head) < 2:
                    return
                telegram = stream.recv(struct.unpack("<H", head)[0])
                reply = answer(telegram)
                if answering and reply is not None:
                    framed = struct.pack("<H", len(reply)) + reply
                    stream.sendall(framed[:3])
                    time.sleep(0.01)
                    stream.sendall(framed[3:])
    threading.Thread(target=serve, daemon=True).start()


def test_bluetooth_frames_each_telegram_behind_its_length(replies):
    ours, theirs = socket.socketpair()
    bluetooth_peer(theirs, replies)
    brick = RFCOMMSock("00:16:53:00:00:01", 0.5, stream=ours).connect()
    assert brick.get_battery_level() == 8200
    assert brick.get_device_info()[0] == "NXT-twin"
    assert brick._sock.type == "bluetooth"
    brick.close()


def test_a_silent_bluetooth_brick_is_a_timeout_within_the_link_timeout(replies):
    ours, theirs = socket.socketpair()
    bluetooth_peer(theirs, replies, answering=False)
    brick = RFCOMMSock("00:16:53:00:00:01", 0.3, stream=ours).connect()
    assert ours.gettimeout() == 0.3, "the link's timeout on the stream itself"
    started = time.perf_counter()
    with pytest.raises(TimeoutError):
        brick.get_battery_level()
    # one timeout, not a retry; a loaded machine only wakes the test later (measured 2026-12-25
    # at a load of 8.7 on 2 cores: 0.300 to 0.312 s over 20 tries)
    assert 0.25 < time.perf_counter() - started < 5.0
    brick.close()


def test_bluetooth_without_an_address_or_a_radio_is_one_clear_line(tmp_path):
    with pytest.raises(BrickMissing, match="set bluetooth_address"):
        RFCOMMSock("", 0.5).connect()
    with pytest.raises(cosim.RunError) as failed:
        cosim.run(SCENARIO, tmp_path, progress=False,
                  set_values={"robot.backend": "bluetooth", "robot.bluetooth_address": "00:16:53:00:00:01"})
    message = str(failed.value)
    assert "\n" not in message
    assert ("this Python has no Bluetooth sockets" in message
            or "no NXT brick answers at Bluetooth address 00:16:53:00:00:01" in message), message


class Endpoint:
    """Stands in for a pyusb endpoint of a brick that never answers: a transfer waits its
    ``timeout`` (ms) and raises pyusb's timeout error; without one pyusb waits its default 1 s."""

    def __init__(self):
        self.timeouts = []

    def _wait(self, timeout):
        self.timeouts.append(timeout)
        time.sleep((timeout or 1000) / 1000.0)
        raise usb.core.USBTimeoutError("Operation timed out")

    def write(self, data, timeout=None):
        self._wait(timeout)

    def read(self, size, timeout=None):
        self._wait(timeout)


class USBLink:
    """nxt-python's USBSock after connecting, as far as the bounded sock uses it."""

    def __init__(self):
        self._epout, self._epin = Endpoint(), Endpoint()

    def close(self):
        pass


def test_usb_transfers_are_bounded_by_the_link_timeout():
    import nxt.brick
    link = USBLink()
    brick = nxt.brick.Brick(BoundedUSBSock(link, 0.2))
    with pytest.raises(OSError, match="timed out"):  # pyusb's timeout is an OSError: the adapter's lost link
        brick.get_battery_level()
    # what the endpoints were asked to wait, not the wall clock's (a loaded machine's) time
    assert link._epout.timeouts == [200] and link._epin.timeouts == [], "one bounded transfer, no retry"
