"""The board emulator (the real firmware core behind a pty) driven over a real serial port.

Every wait is a deadline on something observed in telemetry, never a sleep.
"""
import math
import pathlib
import signal
import subprocess
import sys
import time

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg'))

from rlp_driver_pkg import emulator as E  # noqa: E402
from rlp_driver_pkg import protocol as P  # noqa: E402
from rlp_driver_pkg.fault_proxy import FaultyLine  # noqa: E402
from rlp_driver_pkg.serial_link import BoardLink, LinkError  # noqa: E402


@pytest.fixture()
def board(tmp_path):
    emu = E.BoardEmulator(link=tmp_path / 'ttyRLP').start()
    yield emu
    emu.stop()


@pytest.fixture()
def link(board):
    with BoardLink(board.port) as link:
        yield link


def telemetry(link, timeout, predicate=lambda t: True):
    frame = link.wait_for(lambda f: f.type == P.TELEMETRY and predicate(f.message), timeout)
    return frame.message if frame else None


def drive(link, targets, laser, seconds, period=0.02, until=None):
    """Sends joint targets, then LASER, every `period` s for `seconds` (as driver_node does), or
    until the telemetry satisfies `until`; returns the telemetry received meanwhile."""
    seen = []
    end = time.monotonic() + seconds
    while time.monotonic() < end and not (until and seen and until(seen[-1])):
        link.send(P.JointTargets(targets))
        link.send(P.Laser(laser))
        next_send = time.monotonic() + period
        while (left := next_send - time.monotonic()) > 0:
            seen += [f.message for f in link.read(left) if f.type == P.TELEMETRY]
    return seen


def test_handshake_reports_versions_and_limits(link):
    reply = link.handshake()
    assert reply.protocol_version == P.PROTOCOL_VERSION
    assert reply.firmware_version[0] >= 1
    assert reply.joint_count == 2
    assert reply.watchdog_ms == 200
    assert reply.telemetry_period_ms <= 20                      # >= 50 Hz
    pan, tilt = reply.limits
    assert (pan.min, pan.max) == pytest.approx((-math.pi / 2, math.pi / 2))
    assert (tilt.min, tilt.max) == pytest.approx((-math.radians(60), math.radians(45)))


def test_boots_safe(link):
    t = telemetry(link, 1.0)
    assert t is not None and not t.laser and t.faults & P.FAULT_WATCHDOG


def test_commands_reach_the_board_and_telemetry_comes_back(link):
    link.handshake()
    at_target = lambda t: (t.positions == pytest.approx([0.4, -0.2], abs=1e-3)  # noqa: E731
                           and t.laser and not t.faults & P.FAULT_WATCHDOG)
    seen = drive(link, [0.4, -0.2], True, 10.0, until=at_target)  # about 0.15 s at 3 rad/s
    last = seen[-1]
    assert at_target(last), last
    assert len(last.velocities) == 2
    # The board's clock runs forward in its telemetry. (That it sends at 50 Hz is test_board.c's,
    # on a virtual clock: the emulator is a process on a shared machine, which may run it late.)
    stamps = [t.time_ms for t in seen]
    assert len(stamps) >= 2 and stamps == sorted(stamps) and stamps[-1] > stamps[0]
    assert last.crc_errors == last.framing_errors == last.seq_gaps == last.rejected == 0


def test_motion_is_rate_limited(link):
    link.handshake()
    link.send(P.Laser(False))
    seq = link.send(P.Heartbeat())          # the board's time before the first target
    reply = link.wait_for(lambda f: f.type == P.HEARTBEAT_REPLY and f.message.host_seq == seq, 1.0)
    t0_ms = reply.message.time_ms
    seen = drive(link, [1.2, 0.0], False, 0.2)
    # 3 rad/s from 0, by the board's own clock (not how long the host took to read it).
    assert seen and all(t.positions[0] <= 3.0 * (t.time_ms - t0_ms) / 1000 + 0.01 for t in seen)
    assert any(t.faults & P.FAULT_RATE_LIMITED for t in seen)


def test_laser_off_within_250_ms_after_commands_stop(link):
    """Off after the last valid joint command, never before the 200 ms watchdog, by the
    board's own clock. (On time to the millisecond is test_board.c's, on a virtual clock;
    the emulator is a process on a shared machine, so the bounds here are the sure ones.)"""
    link.handshake()
    seen = drive(link, [0.1, 0.1], True, 5.0, until=lambda t: t.laser)
    assert seen[-1].laser
    # The last command reaches the board after the telemetry we last read (board time
    # `before`) and before the HEARTBEAT sent after it is answered (board time reply's).
    before = seen[-1].time_ms
    link.send(P.JointTargets([0.1, 0.1]))                       # the last command
    seq = link.send(P.Heartbeat())
    reply = link.wait_for(lambda f: f.type == P.HEARTBEAT_REPLY and f.message.host_seq == seq, 1.0)
    assert reply is not None
    last_on = None
    while True:
        t = telemetry(link, 1.0)
        assert t is not None, 'telemetry stopped'
        if not t.laser:
            break
        last_on = t
    assert t.time_ms - before >= 200, (before, t.time_ms)     # whenever in between it arrived
    assert t.time_ms - reply.message.time_ms < 2000
    assert t.faults & P.FAULT_WATCHDOG and t.watchdog_trips == seen[-1].watchdog_trips + 1
    assert last_on is not None and last_on.laser                 # it did not trip early
    # Held where it was: the next telemetry shows no motion and no laser.
    later = telemetry(link, 1.0)
    assert not later.laser and later.positions == pytest.approx(t.positions, abs=1e-3)


def test_laser_frames_alone_never_light_the_beam():
    """/rlp/laser's frames without joint targets, or with NaN ones, at 20 Hz: refused."""
    watched = E.BoardEmulator(watch_laser=True).start()
    try:
        with BoardLink(watched.port) as link:
            link.handshake()
            for targets in (None, [math.nan, 0.0], [0.0, math.inf]):
                for _ in range(10):
                    if targets:
                        link.send(P.JointTargets(targets))
                    link.send(P.Laser(True))
                    link.read(0.05)
            # Every frame refused: 10 LASER alone, then 20 bad targets and their 20 LASERs.
            t = telemetry(link, 2.0, lambda t: t.rejected >= 50)
            assert t is not None and t.rejected == 50
            assert not t.laser and t.faults & P.FAULT_WATCHDOG
            # A valid target arms it: the same laser frame now lights the beam.
            link.send(P.JointTargets([0.0, 0.0]))
            link.send(P.Laser(True))
            assert telemetry(link, 1.0, lambda t: t.laser) is not None
    finally:
        watched.stop()                      # joins the thread that reads the laser's log
    assert [on for _, on, _ in watched.laser_events] == [True]       # never lit before


def test_a_nan_target_switches_the_laser_off_at_once(link):
    link.handshake()
    lit = drive(link, [0.1, 0.1], True, 5.0, until=lambda t: t.laser)[-1]
    assert lit.laser
    link.send(P.JointTargets([math.nan, 0.1]))
    seq = link.send(P.Heartbeat())
    reply = link.wait_for(lambda f: f.type == P.HEARTBEAT_REPLY and f.message.host_seq == seq, 1.0)
    # The first telemetry after the NaN frame's arrival shows the laser off, long before a trip.
    t = telemetry(link, 1.0, lambda t: t.time_ms >= reply.message.time_ms)
    assert not t.laser and t.watchdog_trips == lit.watchdog_trips
    # LASER on before a valid target follows is refused, even within the watchdog period of
    # the last valid one; a valid target arms it again.
    seq = link.send(P.Laser(True))
    err = link.wait_for(lambda f: f.type == P.ERROR and f.message.about_seq == seq, 1.0)
    assert err is not None and err.message.code == P.ERR_NOT_ARMED
    assert drive(link, [0.1, 0.1], True, 5.0, until=lambda t: t.laser)[-1].laser


def test_laser_stays_off_until_a_fresh_laser_command(link):
    link.handshake()
    lit = drive(link, [0.0, 0.0], True, 5.0, until=lambda t: t.laser)[-1]
    assert lit.laser
    tripped = telemetry(link, 1.0, lambda t: t.watchdog_trips > lit.watchdog_trips)
    assert tripped is not None and not tripped.laser
    link.send(P.JointTargets([0.0, 0.0]))                              # joints alone...
    t = telemetry(link, 1.0, lambda t: not t.faults & P.FAULT_WATCHDOG)
    assert t is not None and not t.laser
    for _ in range(3):                                                  # ...keep it dark
        link.send(P.JointTargets([0.0, 0.0]))
        t = telemetry(link, 1.0, lambda f: f.time_ms > t.time_ms)
        assert t is not None and not t.laser
    link.send(P.Laser(True))                                            # ...then a fresh LASER on
    assert telemetry(link, 1.0, lambda t: t.laser) is not None


def test_bad_values_rejected_or_clamped(link):
    link.handshake()
    seq = link.send(P.JointTargets([math.nan, 0.0]))
    err = link.wait_for(lambda f: f.type == P.ERROR, 1.0)
    assert err is not None and err.message.code == P.ERR_BAD_VALUE
    assert err.message.about_seq == seq and err.message.detail == 0
    seq = link.send(P.JointTargets([0.0, 0.0, 0.0]))
    err = link.wait_for(lambda f: f.type == P.ERROR, 1.0)
    assert err.message.code == P.ERR_BAD_LENGTH and err.message.about_seq == seq
    limits = [math.pi / 2, -math.radians(60)]
    seen = drive(link, [9.0, -9.0], False, 10.0,
                 until=lambda t: t.positions == pytest.approx(limits, abs=1e-3))
    assert seen[-1].faults & P.FAULT_CLAMPED
    assert seen[-1].positions == pytest.approx(limits, abs=1e-3)
    assert seen[-1].rejected == 2


def test_heartbeat_round_trip(link):
    link.handshake()
    seq = link.send(P.Heartbeat())
    reply = link.wait_for(lambda f: f.type == P.HEARTBEAT_REPLY, 1.0)
    assert reply is not None and reply.message.host_seq == seq


def test_faulty_line_resynchronizes_with_counters_rising(board):
    with FaultyLine(board.pty, drop=0.01, flip=0.01, seed=7) as line, BoardLink(line.port) as link:
        link.handshake(timeout=5.0, attempts=20)
        seen = drive(link, [0.3, 0.2], True, 3.0)
        assert line.dropped > 0 and line.flipped > 0
        # The host threw damaged frames away and kept decoding.
        assert link.decoder.crc_errors + link.decoder.framing_errors > 10
        assert len(seen) > 30                                   # telemetry keeps coming
        last = seen[-1]
        # The board counted what reached it damaged or not at all, and still acted on the rest.
        assert last.crc_errors + last.framing_errors > 5 and last.seq_gaps > 0
        assert last.positions == pytest.approx([0.3, 0.2], abs=1e-2)
        assert sum(t.laser for t in seen[-10:]) >= 8             # commands keep it alive
        assert all(all(math.isfinite(v) for v in t.positions) for t in seen)


def test_kill_and_restart_is_recovered(board, tmp_path):
    link = BoardLink(board.port).open()
    try:
        link.handshake()
        drive(link, [0.5, 0.0], True, 0.2)
        board.kill()                                            # the board vanishes mid-stream
        deadline = time.monotonic() + 2.0
        with pytest.raises(LinkError):
            while time.monotonic() < deadline:
                link.read(0.05)
                link.send(P.JointTargets([0.5, 0.0]))
        assert not link.is_open

        # Same stable name, a new pty; start() returns once the link points at it.
        restarted = E.BoardEmulator(link=board.link).start()
        try:
            link.open()
            assert link.handshake().joint_count == 2
            t = telemetry(link, 1.0)
            assert t is not None and not t.laser and t.faults & P.FAULT_WATCHDOG   # a fresh board
            assert drive(link, [0.2, 0.1], True, 5.0, until=lambda t: t.laser)[-1].laser
        finally:
            restarted.stop()
    finally:
        link.close()


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_signal_exits_cleanly_and_removes_the_link(board, signum):
    assert pathlib.Path(board.link).is_symlink()
    board.proc.send_signal(signum)
    assert board.proc.wait(3.0) == 0
    assert not pathlib.Path(board.link).exists()


def test_bad_option_is_a_one_line_error():
    proc = subprocess.run([E.find_binary(), '--baud', 'fast'], capture_output=True, text=True, timeout=5)
    assert proc.returncode == 2
    assert proc.stderr.splitlines()[0] == 'rlp_board_emulator: bad option or value: --baud fast'


def test_console_script_explains_a_missing_binary(monkeypatch, capsys):
    monkeypatch.setenv(E.ENV_VAR, '/nonexistent/rlp_board_emulator')
    assert E.main([]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'RLP_BOARD_EMULATOR=/nonexistent/rlp_board_emulator' in err[0]


def test_link_never_replaces_a_file_that_is_not_a_symlink(tmp_path):
    precious = tmp_path / 'notes.txt'
    precious.write_text('keep me')
    proc = subprocess.run([E.find_binary(), '--link', str(precious)], capture_output=True, text=True, timeout=5)
    assert proc.returncode == 2 and 'not a symlink' in proc.stderr
    assert precious.read_text() == 'keep me'
