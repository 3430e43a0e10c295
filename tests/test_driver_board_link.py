"""BoardConnection (board_link.py), the driver's link state machine, without ROS: against the
board emulator over a real pty, and a scripted pty peer for another protocol version.

The real clock drives what needs the board to answer; the backoff runs on a virtual clock
(each attempt at the time it is due), so no test waits for a delay to pass. Every wait is a
deadline on an observed state, never a sleep.
"""
import math
import pathlib
import select
import sys
import time

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg'))

from rlp_description import kinematics as K  # noqa: E402
from rlp_driver_pkg import protocol as P  # noqa: E402
from rlp_driver_pkg.board_link import CONNECTING, DOWN, UP, BoardConnection  # noqa: E402
from rlp_driver_pkg.emulator import BoardEmulator  # noqa: E402
from rlp_driver_pkg.serial_link import BoardLink  # noqa: E402
from scripted_board import ScriptedBoard  # noqa: E402


class Log:
    """Stands in for the node's logger: keeps every line, throttled or not."""

    def __init__(self):
        self.lines = []

    def info(self, message, **kwargs):
        self.lines.append(('info', message))

    def warning(self, message, **kwargs):
        self.lines.append(('warning', message))

    def error(self, message, **kwargs):
        self.lines.append(('error', message))


def connection(port, **timing):
    timing = {'backoff_min_s': 0.1, 'backoff_max_s': 0.4, **timing}
    return BoardConnection(BoardLink(str(port)), K.JOINT_NAMES, K.JOINT_LIMITS, Log(),
                           watchdog_s=0.2, **timing)


def poll_until(conn, predicate, timeout=5.0, command=None):
    """Polls on the real clock until predicate(); returns the telemetry seen meanwhile.
    command: (positions, laser) sent every 50 ms, as policy_node does (laser None: no request)."""
    deadline = time.monotonic() + timeout
    seen, next_send = [], 0.0
    while not predicate():
        now = time.monotonic()
        assert now < deadline, f'not reached within {timeout} s: {conn.state} ({conn.status})'
        if command is not None and now >= next_send:
            conn.command(list(K.JOINT_NAMES), command[0], now)
            if command[1] is not None:                 # None: joint commands alone
                conn.request_laser(command[1], now)
            next_send = now + 0.05
        seen += conn.poll(now)
        if conn.link.is_open:                          # wait for the board's bytes, briefly
            select.select([conn.link.fileno()], [], [], 0.01)
        else:
            time.sleep(0.01)  # polling the retry time, bounded by the deadline above
    return seen


@pytest.fixture()
def board(tmp_path):
    emu = BoardEmulator(link=tmp_path / 'ttyRLP').start()
    yield emu
    emu.stop()


@pytest.fixture()
def conn(board):
    c = connection(board.port)
    yield c
    c.close()


def test_connect_and_handshake(conn):
    assert conn.state == DOWN and conn.status == 'not connected yet'
    conn.poll(time.monotonic())                    # the first attempt is due at once
    assert conn.state == CONNECTING                # port open, HELLO sent
    poll_until(conn, lambda: conn.state == UP)
    assert conn.status == 'connected' and conn.counts['reconnects'] == 1
    assert conn.hello.protocol_version == P.PROTOCOL_VERSION and conn.hello.joint_count == 2
    assert ('info', f'board on {conn.link.port}: protocol 1, firmware 1.1.1, 2 joints, '
            'telemetry every 20 ms') in conn.log.lines
    seen = poll_until(conn, lambda: conn.telemetry is not None)
    assert seen and seen[-1] is conn.telemetry


def test_commands_move_the_joints_and_light_the_laser_once_linked(conn):
    poll_until(conn, lambda: conn.state == UP)
    poll_until(conn, lambda: conn.telemetry is not None and conn.telemetry.laser
               and conn.telemetry.positions == pytest.approx([0.3, -0.2], abs=1e-3),
               command=([0.3, -0.2], True))
    ok, message = conn.health(time.monotonic())
    assert ok and message == 'connected, laser on'
    assert conn.values(time.monotonic())['link'] == 'up'


def test_a_command_stamped_a_watchdog_period_or_more_from_now_is_stale(conn):
    poll_until(conn, lambda: conn.state == UP)
    names = list(K.JOINT_NAMES)
    now = time.monotonic()
    conn.command(names, [0.0, 0.0], now, age_s=0.199)           # within the period: a command
    conn.request_laser(True, now)
    assert conn.gate.wanted(now) and conn.gate.sent is True
    for age_s in (0.2, -0.2, 3.0):                              # stale: refused, the laser off
        conn.command(names, [0.0, 0.0], now, age_s=age_s)
        assert conn.gate.sent is False and not conn.gate.wanted(now)
        conn.command(names, [0.0, 0.0], now)                    # unstamped: by its arrival
        assert not conn.gate.wanted(now)                        # off until a new request
        conn.request_laser(True, now)
        assert conn.gate.wanted(now)
    assert conn.counts['stale_commands'] == 3 and conn.counts['rejected_commands'] == 0
    assert sum('stale, laser off' in line for _, line in conn.log.lines) == 3


def test_a_trip_of_the_boards_own_watchdog_drops_the_laser_request():
    """The board trips while the host's commands are fresh (its targets lost on the line): the
    driver stops asking for the beam until a new request, as after its own trip."""
    board = ScriptedBoard(positions=[0.0, 0.0], laser=True)
    conn = connection(board.port)
    conn.gate.mismatch_s = 60.0         # the board's bit disagreeing meanwhile is no fault here
    try:
        poll_until(conn, lambda: conn.state == UP)
        poll_until(conn, lambda: P.Laser(True) in board.received, command=([0.0, 0.0], True))
        board.laser, board.watchdog_trips = False, 1
        # commands go on meanwhile, so that the host's own watchdog cannot be what drops it
        poll_until(conn, lambda: conn.telemetry.watchdog_trips == 1, command=([0.0, 0.0], None))
        assert not conn.gate.requested and conn.gate.sent is False and conn.gate.trips == 0
        assert any('the board tripped its watchdog' in line for _, line in conn.log.lines)
        # Fresh commands alone do not ask for it again...
        sent = len(board.received)
        poll_until(conn, lambda: sum(isinstance(m, P.JointTargets) for m in board.received[sent:]) >= 5,
                   command=([0.0, 0.0], None))
        assert P.Laser(True) not in board.received[sent:]
        # ...a new request after them does.
        poll_until(conn, lambda: P.Laser(True) in board.received[sent:], command=([0.0, 0.0], True))
    finally:
        conn.close()
        board.stop()


def test_a_laser_fault_stays_an_error_in_diagnostics_for_5_s(conn):
    poll_until(conn, lambda: conn.state == UP and conn.telemetry is not None)
    t = time.monotonic()
    conn.gate.last_fault, conn.gate.last_fault_at = 'board laser still on 500 ms after ...', t
    for later, ok in ((0.0, False), (4.99, False), (5.0, True)):
        healthy, message = conn.health(t + later)
        assert healthy is ok, (later, message)
    assert 'laser fault: board laser still on' in conn.health(t + 1.0)[1]


def test_a_board_of_another_protocol_version_is_refused_and_retried_late():
    peer = ScriptedBoard(version=2)
    c = connection(peer.port)
    try:
        poll_until(c, lambda: c.status == 'version mismatch')
        assert c.state == DOWN and c.hello is None and c.counts['reconnects'] == 0
        errors = [m for level, m in c.log.lines if level == 'error']
        assert errors and 'speaks version 2, this driver speaks 1' in errors[0]
        # The longest backoff at once: a board that needs an update will not get one soon.
        assert ('warning', 'board link down (version mismatch); retrying in 0.40 s') in c.log.lines
        assert c.backoff_max_s == 0.4 and not c.health(time.monotonic())[0]
    finally:
        c.close()
        peer.stop()


def test_a_lost_link_backs_off_doubling_then_reconnects(board):
    c = connection(board.port)
    try:
        poll_until(c, lambda: c.state == UP)
        board.kill()                                   # unplugged: the pty and its link go
        pathlib.Path(board.link).unlink(missing_ok=True)
        poll_until(c, lambda: c.state == DOWN)
        assert c.telemetry is None and not c.gate.wanted(time.monotonic())
        # A virtual clock from here: each attempt at the time it is due; each fails.
        delays = []
        for _ in range(4):
            due = c.next_attempt
            failures = c.counts['open_failures']
            c.poll(due - 1e-3)                         # not yet due: no attempt
            assert c.counts['open_failures'] == failures
            c.poll(due)
            assert c.counts['open_failures'] == failures + 1 and 'cannot open' in c.status
            delays.append(c.next_attempt - due)
        assert delays == pytest.approx([0.2, 0.4, 0.4, 0.4])   # doubling, capped at the max

        replugged = BoardEmulator(link=board.link).start()
        try:
            c.next_attempt = -math.inf                 # skip the rest of the wait
            poll_until(c, lambda: c.state == UP)
            assert c.counts['reconnects'] == 2 and c.backoff_s == c.backoff_min_s
            # Laser off after a reconnect until a fresh request follows fresh commands.
            assert c.gate.sent is False and not c.gate.requested
        finally:
            replugged.stop()
    finally:
        c.close()


def test_a_silent_board_takes_the_link_down():
    peer = ScriptedBoard()                             # answers HELLO, sends no telemetry
    c = connection(peer.port, silence_timeout_s=0.2)
    try:
        poll_until(c, lambda: c.state == UP)
        poll_until(c, lambda: c.state == DOWN)
        assert c.status == 'no telemetry for 0.20 s'
    finally:
        c.close()
        peer.stop()
