"""The host-side protocol module against the vectors the C tests read, and its stream decoder."""
import math
import pathlib
import random
import struct
import sys

import pytest

# Importable from a bare checkout as well as from the sourced workspace.
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg'))

from rlp_driver_pkg import protocol as P  # noqa: E402

VECTORS = pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg' / 'firmware' / 'test_vectors.txt'


def read_vectors(kind):
    for line in VECTORS.read_text().splitlines():
        tokens = line.split('#', 1)[0].split()
        if tokens and tokens[0] == kind:
            yield tokens[1:]


def unhex(s):
    return b'' if s == '-' else bytes.fromhex(s)


def fields(tokens):
    return dict(t.split('=', 1) for t in tokens)


def floats(s):
    return [float(v) for v in s.split(',')]


def ints(s):
    return [int(v, 0) for v in s.split(',')]


def message_from_fields(name, f):
    """The message a `frame` vector describes, built from its key=value fields."""
    if name == 'hello':
        return P.Hello()
    if name == 'heartbeat':
        return P.Heartbeat()
    if name == 'hello_reply':
        limits = [P.JointLimit(*v) for v in zip(floats(f['min']), floats(f['max']), floats(f['max_speed']))]
        return P.HelloReply(int(f['version']), tuple(ints(f['firmware'])), int(f['telemetry_period_ms']),
                            int(f['watchdog_ms']), limits)
    if name == 'joint_targets':
        return P.JointTargets(floats(f['pos']))
    if name == 'laser':
        return P.Laser(bool(int(f['on'])))
    if name == 'heartbeat_reply':
        return P.HeartbeatReply(int(f['host_seq']), int(f['time_ms']))
    if name == 'telemetry':
        return P.Telemetry(int(f['time_ms']), floats(f['pos']), floats(f['vel']), bool(int(f['laser'])),
                           int(f['ack_seq']), int(f['faults'], 0), int(f['crc_errors']),
                           int(f['framing_errors']), int(f['seq_gaps']), int(f['rejected']),
                           int(f['watchdog_trips']))
    if name == 'error':
        return P.ErrorReport(int(f['code']), int(f['about_type']), int(f['about_seq']), int(f['detail']))
    raise AssertionError(f'vector for unknown message {name}')


def test_vector_file_covers_every_message():
    names = {tokens[0] for tokens in read_vectors('frame')}
    assert names == {'hello', 'hello_reply', 'joint_targets', 'laser', 'heartbeat',
                     'heartbeat_reply', 'telemetry', 'error'}
    assert list(read_vectors('crc')) and list(read_vectors('cobs')) and list(read_vectors('stream'))


@pytest.mark.parametrize('data,crc', list(read_vectors('crc')))
def test_crc_vectors(data, crc):
    assert P.crc16(unhex(data)) == int(crc, 16)


@pytest.mark.parametrize('raw,stuffed', list(read_vectors('cobs')))
def test_cobs_vectors(raw, stuffed):
    assert P.cobs_encode(unhex(raw)) == unhex(stuffed)
    assert P.cobs_decode(unhex(stuffed)) == unhex(raw)


@pytest.mark.parametrize('tokens', list(read_vectors('frame')), ids=lambda t: f'{t[0]}-{t[1]}')
def test_frame_vectors(tokens):
    name, seq, *kv, wire = tokens
    message = message_from_fields(name, fields(kv))
    assert P.encode_frame(message, int(seq)).hex() == wire
    frames = P.StreamDecoder().feed(bytes.fromhex(wire))
    assert len(frames) == 1
    frame = frames[0]
    assert (frame.version, frame.type, frame.seq) == (P.PROTOCOL_VERSION, message.TYPE, int(seq))
    assert frame.message == message


@pytest.mark.parametrize('tokens', list(read_vectors('stream')), ids=lambda t: t[0][:16])
def test_stream_vectors(tokens):
    data, *kv = tokens
    expect = {k: int(v) for k, v in fields(kv).items()}
    decoder = P.StreamDecoder()
    frames = decoder.feed(bytes.fromhex(data))
    assert (len(frames), decoder.crc_errors, decoder.framing_errors) == \
        (expect['frames'], expect['crc'], expect['framing'])


def test_cobs_round_trip_every_length():
    rng = random.Random(1)
    for n in range(0, 600):
        data = bytes(rng.choice([0, rng.randrange(256)]) for _ in range(n))
        stuffed = P.cobs_encode(data)
        assert 0 not in stuffed
        assert len(stuffed) <= n + n // 254 + 1
        assert P.cobs_decode(stuffed) == data


def test_decoder_resynchronizes_on_garbage_and_damage():
    rng = random.Random(2)
    good = [P.encode_frame(P.JointTargets([0.1 * i, -0.1 * i]), i) for i in range(200)]
    stream = bytearray()
    damaged = 0
    for i, wire in enumerate(good):
        if i % 10 == 3:
            stream += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 90)))
            stream += b'\x00'                          # garbage, then a delimiter
        if i % 10 == 7:
            wire = bytearray(wire)
            wire[rng.randrange(len(wire) - 1)] ^= 1 << rng.randrange(8)
            damaged += 1
        stream += wire
    decoder = P.StreamDecoder()
    frames = []
    for k in range(0, len(stream), 7):                # arrives in small pieces
        frames += decoder.feed(stream[k:k + 7])
    assert all(isinstance(f.message, P.JointTargets) for f in frames)
    survivors = {f.seq for f in frames}
    # Every undamaged frame gets through; the damaged ones are counted, not delivered.
    assert survivors == {i for i in range(200) if i % 10 != 7}
    assert decoder.crc_errors + decoder.framing_errors >= damaged


def test_oversize_and_malformed_are_clear_errors():
    with pytest.raises(P.ProtocolError, match='joints'):
        P.JointTargets([0.0] * 5).pack()
    with pytest.raises(P.ProtocolError, match='payload is 3 bytes'):
        P.Laser.unpack(b'\x01\x02\x03')
    with pytest.raises(P.ProtocolError, match='0 or 1'):
        P.Laser.unpack(b'\x02')
    body = bytes([P.PROTOCOL_VERSION, 0x42, 0])
    crc = P.crc16(body)
    decoder = P.StreamDecoder()
    assert decoder.feed(P.cobs_encode(body + struct.pack('<H', crc)) + b'\x00') == []
    assert decoder.rejected == 1                      # good CRC, unknown type


def test_other_version_is_read_but_not_parsed():
    wire = P.encode_frame(P.Hello(), 3, version=2)
    (frame,) = P.StreamDecoder().feed(wire)
    assert frame.version == 2 and frame.message is None


def test_telemetry_fault_names_and_floats():
    t = P.Telemetry(0, [math.pi / 4, 0.0], [0.0, 0.0], False, 0, P.FAULT_WATCHDOG | P.FAULT_CLAMPED)
    assert t.fault_names() == ['watchdog', 'clamped']
    back = P.Telemetry.unpack(t.pack())
    assert back.positions[0] == pytest.approx(math.pi / 4, abs=1e-7)
