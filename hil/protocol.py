"""The NXT facts the adapter (:mod:`hil.nxt_robot`) and the simulated brick (:mod:`hil.twin`)
share: motor power against voltage, what an empty sensor port reads, and the telegrams of
nxt-server's socket protocol (raw NXT telegrams; 0x98 asks the link type, 0x99 closes)."""

MAX_POWER = 100  # a motor's power runs from -100 to 100: that share of the battery's voltage
ADC_MAX = 1023  # an analog input's largest reading (10 bits)
UNPLUGGED_COUNTS = ADC_MAX  # an analog input with nothing plugged in; the gyro at rest reads about 600
UNPLUGGED_FROM = 1020  # counts from which a sensor port is taken to be empty

LINK_TYPE, CLOSE = 0x98, 0x99  # nxt-server's one-byte requests (as a message's first byte)
# Direct and system command opcodes
START_PROGRAM, STOP_PROGRAM, CURRENT_PROGRAM = 0x00, 0x01, 0x11
PLAY_TONE, SET_OUTPUT_STATE, SET_INPUT_MODE, GET_OUTPUT_STATE, GET_INPUT_VALUES = 0x03, 0x04, 0x05, 0x06, 0x07
RESET_POSITION, BATTERY_LEVEL, KEEP_ALIVE, VERSIONS, DEVICE_INFO = 0x0A, 0x0B, 0x0D, 0x88, 0x9B
OPEN_WRITE, FILE_CLOSE, FILE_DELETE = 0x81, 0x84, 0x85
ALL_PORTS = 0xFF  # set output state's port: all three (the firmware's; the enhanced one adds 3: A+B)
BRAKE = 0x02  # set output state: the mode bit that brakes (without it power 0 floats)
# Reply statuses
UNKNOWN_OPCODE, INSANE_PACKET, OUT_OF_RANGE, BUS_ERROR, NO_PROGRAM, BAD_PORT = 0xBE, 0xBF, 0xC0, 0xDD, 0xEC, 0xF0
FILE_NOT_FOUND, FILE_BUSY, FILE_EXISTS, ILLEGAL_HANDLE = 0x87, 0x8B, 0x8F, 0x93
FILENAME = 20  # bytes of a file name in a telegram: 19 characters (15.3) and a zero
WATCHDOG = "watchdog.rxe"  # the on-brick watchdog's file (hil/watchdog.nxc compiled; see hil/watchdog.py)
TYPES = (0x00, 0x01, 0x80, 0x81)  # a telegram's first byte: direct, system; 0x80: no reply wanted
#: The NXT's documented telegrams' lengths by opcode, type and opcode bytes included.
LENGTHS = {0x00: 22, 0x01: 2, 0x02: 23, PLAY_TONE: 6, SET_OUTPUT_STATE: 12, SET_INPUT_MODE: 5, GET_OUTPUT_STATE: 3,
           GET_INPUT_VALUES: 3, 0x08: 3, RESET_POSITION: 4, BATTERY_LEVEL: 2, 0x0C: 2, KEEP_ALIVE: 2, 0x0E: 3,
           0x10: 3, 0x11: 2, 0x13: 5,  # direct commands
           0x80: 22, 0x81: 26, 0x82: 5, 0x84: 3, 0x85: 22, 0x86: 22, 0x87: 3, VERSIONS: 2, 0x89: 26, 0x8A: 22,
           0x8B: 26, 0x8C: 22, 0x90: 22, 0x91: 3, 0x92: 3, 0x94: 10, 0x97: 21, 0x98: 17, 0x9A: 2, DEVICE_INFO: 2,
           0xA0: 2, 0xA1: 3, 0xA2: 4, 0xA4: 2}  # system commands
#: Telegrams whose data count they carry: opcode -> (the count's offset and size, the bytes before the data)
COUNTED = {0x09: (3, 1, 4), 0x0F: (3, 1, 5), 0x95: (8, 2, 10)}  # message write, LS write, IO map write
FILE_WRITE = 0x83  # its data runs to the end of the message: the read's end
MAX_TELEGRAM = 256  # bytes; a count beyond is junk


def power_for(volts: float, battery: float) -> int:
    """The motor power that puts ``volts`` on a motor at this battery voltage, within the limits."""
    return int(round(max(-MAX_POWER, min(MAX_POWER, MAX_POWER * volts / battery))))


def volts_for(power: int, battery: float) -> float:
    """The voltage a motor gets at ``power``."""
    return battery * power / MAX_POWER


def telegram_length(data: bytes) -> int | None:
    """The length of the telegram ``data`` starts with (None: more bytes are needed to tell).
    nxt-server's one-byte requests are 1; a byte that starts no telegram is 1; an opcode the
    NXT does not document is its two bytes; a file write runs to the end of ``data``."""
    if data[0] in (LINK_TYPE, CLOSE) or data[0] not in TYPES:
        return 1
    if len(data) < 2:
        return None
    opcode = data[1]
    if opcode == FILE_WRITE:
        return len(data)
    if opcode in COUNTED:
        at, size, before = COUNTED[opcode]
        if len(data) < at + size:
            return None
        length = before + int.from_bytes(data[at:at + size], "little")
        return length if length <= MAX_TELEGRAM else len(data)
    return LENGTHS.get(opcode, 2)


def split_telegrams(data: bytes) -> tuple[list[bytes], bytes]:
    """The whole telegrams in ``data`` (TCP may join several in one read, or cut one) and the
    start of a cut last one, to be completed by the next read."""
    telegrams = []
    while data:
        length = telegram_length(data)
        if length is None or length > len(data):
            break
        telegrams.append(data[:length])
        data = data[length:]
    return telegrams, data
