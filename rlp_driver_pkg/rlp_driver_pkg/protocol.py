"""The board's serial protocol, host side: CRC, COBS, messages and a streaming decoder.

PROTOCOL.md in this package is the specification; firmware/core/ is the board side.
Nothing here touches a serial port (serial_link.py does), so it is easy to test.
"""
import dataclasses
import struct

PROTOCOL_VERSION = 1
MAX_BODY = 64                    # version + type + seq + payload + crc
MIN_BODY = 5
MAX_STUFFED = MAX_BODY + 1       # COBS adds one byte per 254
MAX_JOINTS = 4

# Message types (host -> board below 0x80, board -> host above).
HELLO = 0x01
JOINT_TARGETS = 0x02
LASER = 0x03
HEARTBEAT = 0x04
HELLO_REPLY = 0x81
HEARTBEAT_REPLY = 0x84
TELEMETRY = 0x85
ERROR = 0x86

# Telemetry fault flags.
FAULT_WATCHDOG = 1 << 0
FAULT_CLAMPED = 1 << 1
FAULT_REJECTED = 1 << 2
FAULT_RATE_LIMITED = 1 << 3
FAULT_NAMES = {FAULT_WATCHDOG: 'watchdog', FAULT_CLAMPED: 'clamped',
               FAULT_REJECTED: 'rejected', FAULT_RATE_LIMITED: 'rate_limited'}

# ERROR codes.
ERR_BAD_VERSION = 1
ERR_UNKNOWN_TYPE = 2
ERR_BAD_LENGTH = 3
ERR_BAD_VALUE = 4
ERR_NOT_ARMED = 5          # LASER on with no valid JOINT_TARGETS within the watchdog or since a bad frame
ERROR_NAMES = {ERR_BAD_VERSION: 'bad version', ERR_UNKNOWN_TYPE: 'unknown type',
               ERR_BAD_LENGTH: 'bad length', ERR_BAD_VALUE: 'bad value',
               ERR_NOT_ARMED: 'laser not armed'}


class ProtocolError(ValueError):
    """A frame or message that does not follow PROTOCOL.md."""


# --- CRC-16/CCITT-FALSE ---------------------------------------------------------------

def _crc_table():
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data, crc=0xFFFF):
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor."""
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ _CRC_TABLE[(crc >> 8) ^ byte]
    return crc


# --- COBS -----------------------------------------------------------------------------

def cobs_encode(data):
    """Stuff `data` so it holds no zero byte (the delimiter is not appended)."""
    out = bytearray()
    block = bytearray()
    for i, byte in enumerate(data):
        if byte:
            block.append(byte)
        if not byte or len(block) == 0xFE:
            out.append(len(block) + 1)
            out += block
            block.clear()
            if byte and i == len(data) - 1:
                return bytes(out)      # a full block at the very end needs no empty one after it
    out.append(len(block) + 1)
    out += block
    return bytes(out)


def cobs_decode(data):
    """Undo cobs_encode; raises ProtocolError on a zero byte or a block that overruns."""
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        end = i + code
        if code == 0 or end > n:
            raise ProtocolError('COBS block runs past the end of the frame')
        block = data[i + 1:end]
        if 0 in block:
            raise ProtocolError('zero byte inside a COBS frame')
        out += block
        i = end
        if code < 0xFF and i < n:
            out.append(0)
    return bytes(out)


# --- Messages -------------------------------------------------------------------------
# One dataclass per message; TYPE is its type byte. pack() gives the payload,
# unpack(payload) reads it back and raises ProtocolError on a wrong length.

def _check_len(payload, expected, name):
    if len(payload) != expected:
        raise ProtocolError(f'{name}: payload is {len(payload)} bytes, expected {expected}')


@dataclasses.dataclass
class Hello:
    TYPE = HELLO

    def pack(self):
        return b''

    @classmethod
    def unpack(cls, payload):
        _check_len(payload, 0, 'HELLO')
        return cls()


@dataclasses.dataclass
class JointLimit:
    min: float
    max: float
    max_speed: float


@dataclasses.dataclass
class HelloReply:
    TYPE = HELLO_REPLY
    protocol_version: int
    firmware_version: tuple
    telemetry_period_ms: int
    watchdog_ms: int
    limits: list                 # one JointLimit per joint

    def pack(self):
        out = struct.pack('<BBBBBHH', self.protocol_version, *self.firmware_version,
                          len(self.limits), self.telemetry_period_ms, self.watchdog_ms)
        for lim in self.limits:
            out += struct.pack('<fff', lim.min, lim.max, lim.max_speed)
        return out

    @classmethod
    def unpack(cls, payload):
        if len(payload) < 9:
            raise ProtocolError(f'HELLO_REPLY: payload is {len(payload)} bytes, at least 9 expected')
        ver, major, minor, patch, count, period, wd = struct.unpack_from('<BBBBBHH', payload)
        _check_len(payload, 9 + 12 * count, 'HELLO_REPLY')
        limits = [JointLimit(*struct.unpack_from('<fff', payload, 9 + 12 * i)) for i in range(count)]
        return cls(ver, (major, minor, patch), period, wd, limits)

    @property
    def joint_count(self):
        return len(self.limits)


@dataclasses.dataclass
class JointTargets:
    TYPE = JOINT_TARGETS
    positions: list

    def pack(self):
        if not 1 <= len(self.positions) <= MAX_JOINTS:
            raise ProtocolError(f'JOINT_TARGETS: {len(self.positions)} joints, 1..{MAX_JOINTS} allowed')
        return struct.pack(f'<B{len(self.positions)}f', len(self.positions), *self.positions)

    @classmethod
    def unpack(cls, payload):
        if not payload:
            raise ProtocolError('JOINT_TARGETS: empty payload')
        _check_len(payload, 1 + 4 * payload[0], 'JOINT_TARGETS')
        return cls(list(struct.unpack_from(f'<{payload[0]}f', payload, 1)))


@dataclasses.dataclass
class Laser:
    TYPE = LASER
    on: bool

    def pack(self):
        return bytes([1 if self.on else 0])

    @classmethod
    def unpack(cls, payload):
        _check_len(payload, 1, 'LASER')
        if payload[0] > 1:
            raise ProtocolError(f'LASER: value {payload[0]}, 0 or 1 expected')
        return cls(bool(payload[0]))


@dataclasses.dataclass
class Heartbeat:
    TYPE = HEARTBEAT

    def pack(self):
        return b''

    @classmethod
    def unpack(cls, payload):
        _check_len(payload, 0, 'HEARTBEAT')
        return cls()


@dataclasses.dataclass
class HeartbeatReply:
    TYPE = HEARTBEAT_REPLY
    host_seq: int
    time_ms: int

    def pack(self):
        return struct.pack('<BI', self.host_seq, self.time_ms)

    @classmethod
    def unpack(cls, payload):
        _check_len(payload, 5, 'HEARTBEAT_REPLY')
        return cls(*struct.unpack('<BI', payload))


@dataclasses.dataclass
class Telemetry:
    TYPE = TELEMETRY
    time_ms: int
    positions: list
    velocities: list
    laser: bool
    ack_seq: int
    faults: int
    crc_errors: int = 0
    framing_errors: int = 0
    seq_gaps: int = 0
    rejected: int = 0
    watchdog_trips: int = 0

    def pack(self):
        n = len(self.positions)
        return (struct.pack(f'<IB{n}f{n}f', self.time_ms, n, *self.positions, *self.velocities)
                + struct.pack('<BBH5I', int(self.laser), self.ack_seq, self.faults,
                              self.crc_errors, self.framing_errors, self.seq_gaps,
                              self.rejected, self.watchdog_trips))

    @classmethod
    def unpack(cls, payload):
        if len(payload) < 5:
            raise ProtocolError(f'TELEMETRY: payload is {len(payload)} bytes, at least 5 expected')
        n = payload[4]
        _check_len(payload, 5 + 8 * n + 24, 'TELEMETRY')
        values = struct.unpack_from(f'<{2 * n}f', payload, 5)
        laser, ack, faults, *counters = struct.unpack_from('<BBH5I', payload, 5 + 8 * n)
        t = struct.unpack_from('<I', payload)[0]
        return cls(t, list(values[:n]), list(values[n:]), bool(laser), ack, faults, *counters)

    def fault_names(self):
        return [name for bit, name in FAULT_NAMES.items() if self.faults & bit]


@dataclasses.dataclass
class ErrorReport:
    TYPE = ERROR
    code: int
    about_type: int
    about_seq: int
    detail: int

    def pack(self):
        return bytes([self.code, self.about_type, self.about_seq, self.detail])

    @classmethod
    def unpack(cls, payload):
        _check_len(payload, 4, 'ERROR')
        return cls(*payload)

    def describe(self):
        name = ERROR_NAMES.get(self.code, f'code {self.code}')
        return f'{name} (message 0x{self.about_type:02x}, seq {self.about_seq}, detail {self.detail})'


MESSAGES = {cls.TYPE: cls for cls in
            (Hello, HelloReply, JointTargets, Laser, Heartbeat, HeartbeatReply, Telemetry, ErrorReport)}


# --- Frames ---------------------------------------------------------------------------

@dataclasses.dataclass
class Frame:
    """A received frame: its header and the decoded message (None for another version)."""
    version: int
    type: int
    seq: int
    payload: bytes
    message: object = None


def encode_frame(message, seq, version=PROTOCOL_VERSION):
    """The wire bytes of one message: COBS(header + payload + CRC) + 0x00."""
    body = bytes([version, message.TYPE, seq & 0xFF]) + message.pack()
    if len(body) + 2 > MAX_BODY:
        raise ProtocolError(f'frame body of {len(body) + 2} bytes exceeds {MAX_BODY}')
    crc = crc16(body)
    return cobs_encode(body + bytes([crc & 0xFF, crc >> 8])) + b'\x00'


def decode_body(stuffed):
    """Read one frame from its stuffed bytes (delimiter removed).

    Raises FramingError or CrcError for a damaged frame. A frame of another protocol
    version comes back with message=None; a good-CRC frame whose payload does not
    parse raises ProtocolError.
    """
    try:
        body = cobs_decode(stuffed)
    except ProtocolError as e:
        raise FramingError(str(e)) from None
    if not MIN_BODY <= len(body) <= MAX_BODY:
        raise FramingError(f'frame body of {len(body)} bytes, {MIN_BODY}..{MAX_BODY} allowed')
    crc = body[-2] | (body[-1] << 8)
    if crc16(body[:-2]) != crc:
        raise CrcError('CRC mismatch')
    frame = Frame(body[0], body[1], body[2], bytes(body[3:-2]))
    if frame.version == PROTOCOL_VERSION:
        cls = MESSAGES.get(frame.type)
        if cls is None:
            raise ProtocolError(f'unknown message type 0x{frame.type:02x}')
        frame.message = cls.unpack(frame.payload)
    return frame


class FramingError(ProtocolError):
    pass


class CrcError(ProtocolError):
    pass


class StreamDecoder:
    """Turns a byte stream into frames, resynchronizing at each 0x00 after garbage.

    feed() returns the good frames; the counters say what was thrown away.
    """

    def __init__(self):
        self._buf = bytearray()
        self._overflow = False
        self.frames = 0
        self.crc_errors = 0
        self.framing_errors = 0
        self.rejected = 0          # good CRC but an unknown type or a payload that does not parse

    def feed(self, data):
        out = []
        for byte in data:
            if byte:
                if len(self._buf) < MAX_STUFFED:
                    self._buf.append(byte)
                elif not self._overflow:
                    self._overflow = True
                    self.framing_errors += 1
                continue
            if self._overflow:
                self._overflow = False
            elif self._buf:
                frame = self._take(bytes(self._buf))
                if frame is not None:
                    out.append(frame)
            self._buf.clear()
        return out

    def _take(self, stuffed):
        try:
            frame = decode_body(stuffed)
        except FramingError:
            self.framing_errors += 1
            return None
        except CrcError:
            self.crc_errors += 1
            return None
        except ProtocolError:
            self.rejected += 1
            return None
        self.frames += 1
        return frame
