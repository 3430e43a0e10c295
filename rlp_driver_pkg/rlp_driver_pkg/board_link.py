"""The driver's side of the board, on an explicit clock, no ROS: the link's state machine
and the laser safety rule in one place (driver_node calls it from its callbacks).

The link goes down -> connecting (HELLO sent, waiting for the reply) -> up, and back to
down with a growing backoff when the port vanishes, the board falls silent or speaks another
protocol version. Nothing blocks: poll(now) does what is due and returns.

The laser follows the safety rule (docs/safety.md, laser_gate.py): a laser request lights it
only while valid joint commands keep arriving within the watchdog period; a bad command, a
stale one or a (re)connect switches it off, and LASER frames are resent until the board's
telemetry agrees. Telemetry with NaN/inf values is dropped and counted.
"""
import math

from rlp_description.commands import BadCommand, joint_targets

from . import protocol as P
from .laser_gate import LaserGate
from .serial_link import LinkError

DOWN, CONNECTING, UP = 'down', 'connecting', 'up'
HELLO_ATTEMPTS = 3         # HELLOs within one handshake timeout
FAULT_REPORT_S = 5.0       # diagnostics report a laser fault as an error this long after it
LOG_PERIOD_S = 2.0         # repeated warnings: at most one per call site this often


class BoardConnection:
    """One board behind a serial_link.BoardLink. `log` is a logger with info, warning and
    error (warning takes rclpy's throttle_duration_sec); every `now` is time.monotonic()."""

    def __init__(self, link, joint_names, limits, log, *, watchdog_s, backoff_min_s=0.25,
                 backoff_max_s=4.0, handshake_timeout_s=1.5, silence_timeout_s=0.5):
        self.link, self.joint_names, self.limits, self.log = link, list(joint_names), list(limits), log
        self.gate = LaserGate(watchdog_s)
        self.backoff_min_s, self.backoff_max_s = backoff_min_s, backoff_max_s
        self.handshake_timeout_s, self.silence_timeout_s = handshake_timeout_s, silence_timeout_s
        self.state = DOWN
        self.status = 'not connected yet'
        self.hello = None           # the board's HELLO_REPLY while linked
        self.telemetry = None       # its latest good telemetry while linked
        self.backoff_s = backoff_min_s
        self.next_attempt = -math.inf
        self.hello_attempts = 0
        self.hello_sent_at = -math.inf
        self.last_rx = -math.inf
        self.counts = {'reconnects': 0, 'rejected_commands': 0, 'stale_commands': 0,
                       'clamped_commands': 0, 'withheld_commands': 0, 'board_errors': 0,
                       'bad_telemetry': 0, 'open_failures': 0}

    # ---- commands ----------------------------------------------------------------------
    def command(self, names, positions, now, age_s=None):
        """A joint command: checked, clamped to our and the board's limits, then sent.

        age_s: how old the command's stamp is by the node's clock (None: unstamped, judged by
        its arrival). One a watchdog period old or more, or stamped that far ahead, is stale:
        it waited in a queue (a stalled executor replays its queue at once) or comes from
        another clock, and it switches the laser off as a bad command does."""
        if age_s is not None and not abs(age_s) < self.gate.watchdog_s:
            self.counts['stale_commands'] += 1
            self.log.warning(f'joint command stamped {-age_s * 1000:+.0f} ms from now, a watchdog period or more: '
                             'stale, laser off', throttle_duration_sec=LOG_PERIOD_S)
            self._refuse(now)
            return
        try:
            targets, clamped = joint_targets(names, positions, self.joint_names, self._limits())
        except BadCommand as e:
            self.counts['rejected_commands'] += 1
            self.log.warning(f'joint command rejected, laser off: {e}', throttle_duration_sec=LOG_PERIOD_S)
            self._refuse(now)
            return
        if clamped:
            self.counts['clamped_commands'] += 1
            self.log.warning(f'joint command clamped: {"; ".join(clamped)}', throttle_duration_sec=LOG_PERIOD_S)
        if self.gate.holding:
            self.counts['withheld_commands'] += 1
            self.log.warning(f'joint command withheld: {self.gate.fault}', throttle_duration_sec=LOG_PERIOD_S)
        elif self._send(P.JointTargets(targets), now):
            self.gate.command(now)
        self._update_laser(now)

    def _refuse(self, now):
        self.gate.reject()
        self._update_laser(now)

    def request_laser(self, on, now):
        self.gate.request(on, now)
        self._update_laser(now)

    def _limits(self):
        """Our limits, narrowed to what the board reported."""
        if not self.hello or self.hello.joint_count != len(self.limits):
            return self.limits
        return [(max(lo, b.min), min(hi, b.max)) for (lo, hi), b in zip(self.limits, self.hello.limits)]

    def _update_laser(self, now):
        """Sends the LASER frame the safety rule asks for, if any (laser_gate.py)."""
        if self.state != UP:
            return
        trips, faults = self.gate.trips, self.gate.mismatch_faults
        frame = self.gate.step(now)
        if self.gate.trips > trips:
            self.log.warning(f'no valid joint command for {self.gate.watchdog_s * 1000:.0f} ms: laser off',
                             throttle_duration_sec=LOG_PERIOD_S)
        if self.gate.mismatch_faults > faults:
            self.log.error(f'laser: {self.gate.last_fault}')
        if frame is not None:
            self._send(P.Laser(frame), now)

    def _send(self, message, now):
        if self.state != UP:
            self.log.warning(f'board link {self.state} ({self.status}): command dropped',
                             throttle_duration_sec=LOG_PERIOD_S)
            return False
        try:
            self.link.send(message)
            return True
        except LinkError as e:
            self._link_down(str(e), now)
            return False

    # ---- the link ----------------------------------------------------------------------
    def poll(self, now):
        """Does what is due; returns the good telemetry frames that arrived."""
        if self.state == DOWN:
            if now >= self.next_attempt:
                self._connect(now)
            return []
        try:
            frames = self.link.read()
        except LinkError as e:
            self._link_down(str(e), now)
            return []
        arrived = []
        for frame in frames:
            telemetry = self._on_frame(frame, now)
            if self.state == DOWN:         # a mismatch closed the link: the rest is moot
                return arrived
            if telemetry is not None:
                arrived.append(telemetry)
        if self.state == CONNECTING:
            self._connecting(now)
        elif self.state == UP:
            if now - self.last_rx > self.silence_timeout_s:
                self._link_down(f'no telemetry for {self.silence_timeout_s:.2f} s', now)
            else:
                self._update_laser(now)     # the host's watchdog, and resends
        return arrived

    def _connect(self, now):
        try:
            self.link.open()
        except LinkError as e:
            self.counts['open_failures'] += 1
            self._retry_later(str(e), now)
            return
        self.state = CONNECTING
        self.hello_attempts = 0
        self.hello_sent_at = -math.inf
        self._connecting(now)

    def _connecting(self, now):
        if now - self.hello_sent_at < self.handshake_timeout_s / HELLO_ATTEMPTS:
            return
        if self.hello_attempts == HELLO_ATTEMPTS:
            self.link.close()
            self._retry_later(f'no handshake reply within {self.handshake_timeout_s:.1f} s', now)
            return
        self.hello_attempts += 1
        self.hello_sent_at = now
        try:
            self.link.send(P.Hello())
        except LinkError as e:
            self._link_down(str(e), now)

    def _on_frame(self, frame, now):
        """Handles one frame; returns it as telemetry to publish, or None."""
        self.last_rx = now
        message = frame.message
        board_version = message.protocol_version if isinstance(message, P.HelloReply) else frame.version
        if board_version != P.PROTOCOL_VERSION:
            self._version_mismatch(board_version, now)
        elif isinstance(message, P.HelloReply) and self.state == CONNECTING:
            self._handshake_done(message, now)
        elif isinstance(message, P.Telemetry) and self.state == UP:
            if not all(math.isfinite(v) for v in (*message.positions, *message.velocities)):
                self.counts['bad_telemetry'] += 1
                self.log.warning(f'telemetry dropped: non-finite joint values '
                                 f'{message.positions} {message.velocities}', throttle_duration_sec=LOG_PERIOD_S)
                return None
            if (self.gate.requested and self.telemetry is not None
                    and message.watchdog_trips > self.telemetry.watchdog_trips):
                # The board's watchdog tripped though ours did not (its targets were lost on the
                # line): as after our own trip, off until a new request after fresh commands,
                # rather than resending LASER on into a board that has just switched it off.
                self.log.warning('the board tripped its watchdog: laser request dropped',
                                 throttle_duration_sec=LOG_PERIOD_S)
                self.gate.reject()
                self._update_laser(now)
            self.telemetry = message
            self.gate.telemetry(message.laser)
            return message
        elif isinstance(message, P.ErrorReport):
            self.counts['board_errors'] += 1
            self.log.warning(f'board rejected a frame: {message.describe()}', throttle_duration_sec=LOG_PERIOD_S)
        return None

    def _version_mismatch(self, board_version, now):
        self.link.close()
        self.hello = None
        self.log.error(f'protocol version mismatch: the board on {self.link.port} speaks version '
                       f'{board_version}, this driver speaks {P.PROTOCOL_VERSION}; update one of them')
        self._retry_later('version mismatch', now, backoff_s=self.backoff_max_s)

    def _handshake_done(self, hello, now):
        if hello.joint_count != len(self.joint_names):
            self.link.close()
            self.log.error(f'the board has {hello.joint_count} joints, joint_names lists '
                           f'{len(self.joint_names)}: {self.joint_names}')
            self._retry_later('joint count mismatch', now, backoff_s=self.backoff_max_s)
            return
        self.hello = hello
        self.state = UP
        self.status = 'connected'
        self.backoff_s = self.backoff_min_s
        self.counts['reconnects'] += 1
        # Fail safe after every (re)connect: laser off until a fresh command asks again.
        self.gate.reset()
        self._update_laser(now)
        v = '.'.join(map(str, hello.firmware_version))
        self.log.info(f'board on {self.link.port}: protocol {hello.protocol_version}, firmware {v}, '
                      f'{hello.joint_count} joints, telemetry every {hello.telemetry_period_ms} ms')

    def _link_down(self, reason, now):
        self.link.close()
        if self.state == UP:
            self.log.warning(f'board link lost: {reason}')
        self.gate.reset()
        self.telemetry = None
        self._retry_later(reason, now)

    def _retry_later(self, reason, now, backoff_s=None):
        self.state = DOWN
        self.status = reason
        delay = backoff_s if backoff_s is not None else self.backoff_s
        self.next_attempt = now + delay
        self.backoff_s = min(self.backoff_s * 2, self.backoff_max_s)
        self.log.warning(f'board link down ({reason}); retrying in {delay:.2f} s',
                         throttle_duration_sec=LOG_PERIOD_S)

    def close(self):
        """Leaves the board safe: laser off, then its watchdog holds the joints."""
        if self.state == UP:
            try:
                self.link.send(P.Laser(False))
            except LinkError:
                pass
        self.link.close()
        self.state = DOWN
        self.status = 'closed'

    # ---- diagnostics -------------------------------------------------------------------
    def health(self, now):
        """(ok, message) for the link and the laser, as /diagnostics reports them."""
        t = self.telemetry
        if self.state != UP:
            return False, f'link {self.state}: {self.status}'
        if self.gate.fault or now - self.gate.last_fault_at < FAULT_REPORT_S:
            return False, f'connected, laser fault: {self.gate.fault or self.gate.last_fault}'
        if t is not None and t.faults & P.FAULT_WATCHDOG:
            return True, 'connected, idle (board watchdog holding, laser off)'
        return True, f'connected, laser {"on" if t is not None and t.laser else "off"}'

    def values(self, now):
        """The link's versions and counters, as /diagnostics key-values."""
        hello, t, decoder = self.hello, self.telemetry, self.link.decoder
        values = {
            'link': self.state,
            'port': self.link.port,
            'baud': self.link.baud,
            'protocol_version': P.PROTOCOL_VERSION,
            'board_protocol_version': hello.protocol_version if hello else '',
            'firmware_version': '.'.join(map(str, hello.firmware_version)) if hello else '',
            'host_crc_errors': decoder.crc_errors,
            'host_framing_errors': decoder.framing_errors,
            'host_rejected_frames': decoder.rejected,
            **self.counts,
            'laser_wanted': 'on' if self.gate.wanted(now) else 'off',
            'host_watchdog_trips': self.gate.trips,
            'laser_resends': self.gate.resends,
            'laser_mismatch_faults': self.gate.mismatch_faults,
        }
        if t is not None:
            values.update({
                'laser': 'on' if t.laser else 'off',
                'faults': ','.join(t.fault_names()) or 'none',
                'board_crc_errors': t.crc_errors,
                'board_framing_errors': t.framing_errors,
                'board_seq_gaps': t.seq_gaps,
                'board_rejected': t.rejected,
                'watchdog_trips': t.watchdog_trips,
            })
        return values
