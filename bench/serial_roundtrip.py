"""Serial link round trip against the board emulator over a real pty at 115200 baud.

Measures, host side with pyserial:
- command -> telemetry: a JOINT_TARGETS until the first TELEMETRY that acknowledges it
  (telemetry runs at 50 Hz, so this includes up to one telemetry period of waiting; commands
  go out at a random phase of it);
- heartbeat -> reply: the bare link round trip, the baseline for the figure above;
- the sustained command rate, with at most 64 commands in flight, against what the line
  can carry (10 bits a byte at 115200 baud), and whether the board lost any.
The emulator paces both directions at the baud rate, as a UART would.
"""
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg'))

import _common  # noqa: E402
from rlp_driver_pkg import protocol as P  # noqa: E402
from rlp_driver_pkg.emulator import BoardEmulator  # noqa: E402
from rlp_driver_pkg.serial_link import BoardLink  # noqa: E402

BAUD = 115200


def command_round_trips(link, samples, period_s):
    """Each command goes out at a random phase of the telemetry period, as a 20 Hz
    controller's would; otherwise every sample would wait almost a full period."""
    rng = np.random.default_rng(0)
    out = []
    for i in range(samples):
        link.wait_for(lambda f: False, rng.uniform(0, period_s))
        target = [0.3 * np.sin(i / 20), 0.2 * np.cos(i / 20)]
        t0 = time.perf_counter()
        seq = link.send(P.JointTargets(target))
        frame = link.wait_for(lambda f: f.type == P.TELEMETRY and f.message.ack_seq == seq, 1.0)
        if frame is None:
            raise SystemExit(f'no telemetry acknowledged command {seq} within 1 s')
        out.append(time.perf_counter() - t0)
    return np.array(out)


def heartbeat_round_trips(link, samples):
    out = []
    for _ in range(samples):
        t0 = time.perf_counter()
        seq = link.send(P.Heartbeat())
        frame = link.wait_for(lambda f: f.type == P.HEARTBEAT_REPLY and f.message.host_seq == seq, 1.0)
        if frame is None:
            raise SystemExit(f'no reply to heartbeat {seq} within 1 s')
        out.append(time.perf_counter() - t0)
    return np.array(out)


def sustained_rate(link, seconds, window=64):
    """Commands the board acted on per second, keeping at most `window` unacknowledged."""
    sent = acked = 0
    last_ack = None
    last = None
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        while sent - acked < window:
            seq = link.send(P.JointTargets([0.1, 0.1]))
            sent += 1
            if last_ack is None:
                last_ack = (seq - 1) & 0xFF
        for frame in link.read(0.002):
            if frame.type == P.TELEMETRY:
                last = frame.message
                acked += (last.ack_seq - last_ack) & 0xFF     # window < 256: no ambiguity
                last_ack = last.ack_seq
    elapsed = time.perf_counter() - start
    return acked / elapsed, last


def main():
    args = _common.parser(__doc__.splitlines()[0]).parse_args()
    samples, seconds = (300, 3.0) if args.quick else (3000, 15.0)
    command_bytes = len(P.encode_frame(P.JointTargets([0.0, 0.0]), 0))
    line_rate = BAUD / 10 / command_bytes

    with BoardEmulator('--baud', str(BAUD)) as emu, BoardLink(emu.port, BAUD) as link:
        hello = link.handshake()
        link.send(P.Laser(False))
        rt_cmd = command_round_trips(link, samples, hello.telemetry_period_ms / 1000)
        rt_hb = heartbeat_round_trips(link, samples)
        # The board's counters before and after tell whether the burst lost anything.
        link.send(P.JointTargets([0.1, 0.1]))
        before = link.wait_for(lambda f: f.type == P.TELEMETRY, 1.0).message
        rate, after = sustained_rate(link, seconds)

    ms = lambda a, q: round(float(np.percentile(a, q)) * 1e3, 3)  # noqa: E731
    lost = after.seq_gaps - before.seq_gaps
    figures = {
        'baud': BAUD,
        'telemetry_period_ms': hello.telemetry_period_ms,
        'samples': samples,
        'command_to_telemetry_ms': {'p50': ms(rt_cmd, 50), 'p99': ms(rt_cmd, 99), 'max': ms(rt_cmd, 100)},
        'heartbeat_round_trip_ms': {'p50': ms(rt_hb, 50), 'p99': ms(rt_hb, 99), 'max': ms(rt_hb, 100)},
        'sustained_commands_per_s': round(rate, 1),
        'line_capacity_commands_per_s': round(line_rate, 1),
        'sustained_over_line_capacity': round(rate / line_rate, 3),
        'command_frame_bytes': command_bytes,
        'commands_lost_on_board': lost,
        'board_errors': {'crc': after.crc_errors, 'framing': after.framing_errors,
                         'rejected': after.rejected},
        'sustained_seconds': seconds,
    }
    _common.report(
        'serial_roundtrip', figures, figures['command_to_telemetry_ms']['p50'], 'ms',
        f"command->telemetry p50 at {BAUD} baud over a pty to the emulator, "
        f"p99 {figures['command_to_telemetry_ms']['p99']} ms; heartbeat p50 "
        f"{figures['heartbeat_round_trip_ms']['p50']} ms; sustained {rate:.0f} commands/s = "
        f"{rate / line_rate:.2f} x line capacity, {lost} lost")


if __name__ == '__main__':
    main()
