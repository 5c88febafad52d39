"""The NXT facts the adapter (:mod:`hil.nxt_robot`) and the simulated brick (:mod:`hil.twin`)
share: motor power against voltage, what an empty sensor port reads, and the telegrams of
nxt-server's socket protocol (raw NXT telegrams; 0x98 asks the link type, 0x99 closes)."""

MAX_POWER = 100  # a motor's power runs from -100 to 100: that share of the battery's voltage
UNPLUGGED_COUNTS = 1023  # an analog input with nothing plugged in; the gyro at rest reads about 600
UNPLUGGED_FROM = 1020  # counts from which a sensor port is taken to be empty

LINK_TYPE, CLOSE = 0x98, 0x99  # nxt-server's one-byte requests
# Direct and system command opcodes
PLAY_TONE, SET_OUTPUT_STATE, SET_INPUT_MODE, GET_OUTPUT_STATE, GET_INPUT_VALUES = 0x03, 0x04, 0x05, 0x06, 0x07
RESET_POSITION, BATTERY_LEVEL, KEEP_ALIVE, VERSIONS, DEVICE_INFO = 0x0A, 0x0B, 0x0D, 0x88, 0x9B
ALL_PORTS = 0xFF  # set output state's port: all three (the firmware's; the enhanced one adds 3: A+B)
# Reply statuses
UNKNOWN_OPCODE, INSANE_PACKET, BUS_ERROR, BAD_PORT = 0xBE, 0xBF, 0xDD, 0xF0
#: Telegram lengths by opcode (TCP may deliver two telegrams in one read).
LENGTHS = {SET_OUTPUT_STATE: 12, GET_OUTPUT_STATE: 3, SET_INPUT_MODE: 5, GET_INPUT_VALUES: 3, RESET_POSITION: 4,
           BATTERY_LEVEL: 2, KEEP_ALIVE: 2, PLAY_TONE: 6, DEVICE_INFO: 2, VERSIONS: 2}


def power_for(volts: float, battery: float) -> int:
    """The motor power that puts ``volts`` on a motor at this battery voltage, within the limits."""
    return int(round(max(-MAX_POWER, min(MAX_POWER, MAX_POWER * volts / battery))))


def volts_for(power: int, battery: float) -> float:
    """The voltage a motor gets at ``power``."""
    return battery * power / MAX_POWER


def split_telegrams(data: bytes):
    """The telegrams in ``data``, cut by their known lengths (a last unknown one whole)."""
    while data:
        if data[0] in (LINK_TYPE, CLOSE):
            yield data[:1]
            data = data[1:]
            continue
        length = LENGTHS.get(data[1]) if len(data) > 1 else None
        if length is None or length > len(data):
            yield data
            return
        yield data[:length]
        data = data[length:]
