"""driver_node: the ROS side of the pan-tilt board.

    /rlp/joint_command (sensor_msgs/JointState) --> JOINT_TARGETS --> board
    /rlp/laser (std_msgs/Bool)                  --> LASER         --> board
    /joint_states (sensor_msgs/JointState)      <-- TELEMETRY     <-- board
    /diagnostics (diagnostic_msgs/DiagnosticArray): link, versions, error counters, watchdog
    /rlp/start (std_srvs/Trigger): starts a tracing episode; the driver has nothing to reset,
        it publishes /rlp/episode (std_msgs/Header: stamp = now, frame_id = the episode
        number 1, 2, ...; reliable, transient local, depth 1) for perception_node and
        policy_node, which then use camera frames stamped at or after that stamp

All serial work happens in one timer callback, without blocking: the link goes
down -> connecting (HELLO sent, waiting for the reply) -> up, and back to down with a
growing backoff when the port vanishes or the board falls silent.

The laser follows the safety rule (docs/safety.md, laser_gate.py): /rlp/laser true lights it
only while valid joint commands keep arriving within watchdog_ms; a bad command, a stale
one or a (re)connect switches it off, and the driver resends LASER frames until the board's
telemetry agrees. Telemetry with NaN/inf values is dropped and counted.
"""
import math
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from . import protocol as P
from .commands import BadCommand, joint_targets
from .laser_gate import LaserGate
from .serial_link import BoardLink, LinkError

DOWN, CONNECTING, UP = 'down', 'connecting', 'up'
FAULT_REPORT_S = 5.0       # /diagnostics reports a laser fault as ERROR this long after it
# /rlp/episode: latched, so a node that joins late still learns the current episode.
EPISODE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ThrottledLog:
    """At most one warning per reason every `period` seconds, with a count of the rest."""

    def __init__(self, logger, period=2.0):
        self._logger = logger
        self._period = period
        self._last = {}
        self._suppressed = {}

    def warning(self, reason, message):
        now = time.monotonic()
        if now - self._last.get(reason, -math.inf) < self._period:
            self._suppressed[reason] = self._suppressed.get(reason, 0) + 1
            return
        more = self._suppressed.pop(reason, 0)
        self._last[reason] = now
        self._logger.warning(message + (f' ({more} more since the last report)' if more else ''))


class DriverNode(Node):

    def __init__(self, **kwargs):
        super().__init__('driver_node', **kwargs)
        self.port = self.declare_parameter('port', '/dev/ttyUSB0').value
        self.baud = self.declare_parameter('baud', 115200).value
        self.joint_names = list(self.declare_parameter('joint_names', ['pan_joint', 'tilt_joint']).value)
        mins = list(self.declare_parameter('joint_min', [-math.pi / 2, -math.pi / 3]).value)
        maxs = list(self.declare_parameter('joint_max', [math.pi / 2, math.pi / 4]).value)
        self.watchdog_s = self.declare_parameter('watchdog_ms', 200).value / 1000.0
        self.backoff_min_s = self.declare_parameter('reconnect_min_s', 0.25).value
        self.backoff_max_s = self.declare_parameter('reconnect_max_s', 4.0).value
        self.handshake_timeout_s = self.declare_parameter('handshake_timeout_s', 1.5).value
        self.silence_timeout_s = self.declare_parameter('telemetry_timeout_s', 0.5).value
        poll_hz = self.declare_parameter('poll_hz', 200.0).value
        if not (len(mins) == len(maxs) == len(self.joint_names)) or any(lo > hi for lo, hi in zip(mins, maxs)):
            raise ValueError(f'joint_min/joint_max need one value per joint in {self.joint_names}, min <= max')
        if not 0.0 < self.watchdog_s <= 1.0:
            raise ValueError(f'watchdog_ms must be in (0, 1000], got {self.watchdog_s * 1000:g}')
        if not 1.0 <= poll_hz <= 2000.0:
            raise ValueError(f'poll_hz must be in [1, 2000], got {poll_hz:g}')
        self.limits = list(zip(mins, maxs))
        self.gate = LaserGate(self.watchdog_s)

        self.joint_pub = self.create_publisher(JointState, '/joint_states', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(JointState, '/rlp/joint_command', self.on_joint_command, 10)
        self.create_subscription(Bool, '/rlp/laser', self.on_laser, 10)
        self.episode_pub = self.create_publisher(Header, '/rlp/episode', EPISODE_QOS)
        self.create_service(Trigger, '/rlp/start', self.on_start)
        self.episode = 0
        self.create_timer(1.0 / poll_hz, self.poll)
        self.create_timer(1.0, self.publish_diagnostics)

        self.log = ThrottledLog(self.get_logger())
        self.link = BoardLink(self.port, self.baud)
        self.state = DOWN
        self.status = 'not connected yet'
        self.hello = None
        self.telemetry = None
        self.backoff_s = self.backoff_min_s
        self.next_attempt = 0.0
        self.hello_attempts = 0
        self.hello_sent_at = 0.0
        self.last_rx = 0.0
        self.counts = {'reconnects': 0, 'rejected_commands': 0, 'clamped_commands': 0,
                       'withheld_commands': 0, 'board_errors': 0, 'bad_telemetry': 0,
                       'open_failures': 0}
        self.get_logger().info(f'driving the board on {self.port} at {self.baud} baud')

    # --- commands from ROS ---------------------------------------------------------

    def on_joint_command(self, msg):
        now = time.monotonic()
        limits = self._effective_limits()
        try:
            targets, clamped = joint_targets(list(msg.name), list(msg.position), self.joint_names, limits)
        except BadCommand as e:
            self.counts['rejected_commands'] += 1
            self.log.warning('rejected', f'joint command rejected, laser off: {e}')
            self.gate.reject()
            self._update_laser(now)
            return
        if clamped:
            self.counts['clamped_commands'] += 1
            self.log.warning('clamped', f'joint command clamped: {"; ".join(clamped)}')
        if self.gate.holding:
            self.counts['withheld_commands'] += 1
            self.log.warning('withheld', f'joint command withheld: {self.gate.fault}')
        elif self._send(P.JointTargets(targets)):
            self.gate.command(now)
        self._update_laser(now)

    def on_laser(self, msg):
        now = time.monotonic()
        self.gate.request(bool(msg.data), now)
        self._update_laser(now)

    def _update_laser(self, now):
        """Sends the LASER frame the safety rule asks for, if any (laser_gate.py)."""
        if self.state != UP:
            return
        trips, faults = self.gate.trips, self.gate.mismatch_faults
        frame = self.gate.step(now)
        if self.gate.trips > trips:
            self.log.warning('watchdog', f'no valid joint command for {self.watchdog_s * 1000:.0f} ms: laser off')
        if self.gate.mismatch_faults > faults:
            self.get_logger().error(f'laser: {self.gate.last_fault}')
        if frame is not None:
            self._send(P.Laser(frame))

    def on_start(self, request, response):
        # The real scene needs no reset; the stamp tells perception which frames are new.
        self.episode += 1
        self.episode_pub.publish(Header(stamp=self.get_clock().now().to_msg(),
                                        frame_id=str(self.episode)))
        response.success = True
        response.message = f'episode {self.episode} started (board link {self.state})'
        self.get_logger().info(response.message)
        return response

    def _effective_limits(self):
        """Our limits, narrowed to what the board reported."""
        if not self.hello or self.hello.joint_count != len(self.limits):
            return self.limits
        return [(max(lo, b.min), min(hi, b.max)) for (lo, hi), b in zip(self.limits, self.hello.limits)]

    def _send(self, message):
        if self.state != UP:
            self.log.warning('down', f'board link {self.state} ({self.status}): command dropped')
            return False
        try:
            self.link.send(message)
            return True
        except LinkError as e:
            self._link_down(str(e))
            return False

    # --- the serial link -------------------------------------------------------------

    def poll(self):
        now = time.monotonic()
        if self.state == DOWN:
            if now >= self.next_attempt:
                self._connect(now)
            return
        try:
            frames = self.link.read()
        except LinkError as e:
            self._link_down(str(e))
            return
        for frame in frames:
            self._on_frame(frame, now)
            if self.state == DOWN:         # a mismatch closed the link: the rest is moot
                return
        if self.state == CONNECTING:
            self._connecting(now)
        elif self.state == UP:
            if now - self.last_rx > self.silence_timeout_s:
                self._link_down(f'no telemetry for {self.silence_timeout_s:.2f} s')
            else:
                self._update_laser(now)     # the host's watchdog, and resends

    def _connect(self, now):
        try:
            self.link.open()
        except LinkError as e:
            self.counts['open_failures'] += 1
            self._retry_later(str(e))
            return
        self.state = CONNECTING
        self.hello_attempts = 0
        self.hello_sent_at = -math.inf
        self._connecting(now)

    def _connecting(self, now):
        per_try = self.handshake_timeout_s / 3
        if now - self.hello_sent_at < per_try:
            return
        if self.hello_attempts == 3:
            self.link.close()
            self._retry_later(f'no handshake reply within {self.handshake_timeout_s:.1f} s')
            return
        self.hello_attempts += 1
        self.hello_sent_at = now
        try:
            self.link.send(P.Hello())
        except LinkError as e:
            self._link_down(str(e))

    def _on_frame(self, frame, now):
        self.last_rx = now
        message = frame.message
        board_version = message.protocol_version if isinstance(message, P.HelloReply) else frame.version
        if board_version != P.PROTOCOL_VERSION:
            self._version_mismatch(board_version)
            return
        if isinstance(message, P.HelloReply) and self.state == CONNECTING:
            self._handshake_done(message)
        elif isinstance(message, P.Telemetry) and self.state == UP:
            if not all(math.isfinite(v) for v in (*message.positions, *message.velocities)):
                self.counts['bad_telemetry'] += 1
                self.log.warning('telemetry', f'telemetry dropped: non-finite joint values '
                                 f'{message.positions} {message.velocities}')
                return
            self.telemetry = message
            self.gate.telemetry(message.laser)
            self._publish_joint_states(message)
        elif isinstance(message, P.ErrorReport):
            self.counts['board_errors'] += 1
            self.log.warning(f'board{message.code}', f'board rejected a frame: {message.describe()}')

    def _version_mismatch(self, board_version):
        self.link.close()
        self.hello = None
        self.get_logger().error(f'protocol version mismatch: the board on {self.port} speaks version '
                                f'{board_version}, this driver speaks {P.PROTOCOL_VERSION}; update one of them')
        self._retry_later('version mismatch', backoff_s=self.backoff_max_s)

    def _handshake_done(self, hello):
        if hello.joint_count != len(self.joint_names):
            self.link.close()
            self.get_logger().error(f'the board has {hello.joint_count} joints, joint_names lists '
                                    f'{len(self.joint_names)}: {self.joint_names}')
            self._retry_later('joint count mismatch', backoff_s=self.backoff_max_s)
            return
        self.hello = hello
        self.state = UP
        self.status = 'connected'
        self.backoff_s = self.backoff_min_s
        self.counts['reconnects'] += 1
        # Fail safe after every (re)connect: laser off until a fresh command asks again.
        self.gate.reset()
        self._update_laser(time.monotonic())
        v = '.'.join(map(str, hello.firmware_version))
        self.get_logger().info(f'board on {self.port}: protocol {hello.protocol_version}, firmware {v}, '
                               f'{hello.joint_count} joints, telemetry every {hello.telemetry_period_ms} ms')

    def _link_down(self, reason):
        self.link.close()
        if self.state == UP:
            self.get_logger().warning(f'board link lost: {reason}')
        self.gate.reset()
        self.telemetry = None
        self._retry_later(reason)

    def _retry_later(self, reason, backoff_s=None):
        self.state = DOWN
        self.status = reason
        delay = backoff_s if backoff_s is not None else self.backoff_s
        self.next_attempt = time.monotonic() + delay
        self.backoff_s = min(self.backoff_s * 2, self.backoff_max_s)
        self.log.warning('retry', f'board link down ({reason}); retrying in {delay:.2f} s')

    # --- publishing ----------------------------------------------------------------

    def _publish_joint_states(self, t):
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.name = list(self.joint_names)
        msg.position = [float(v) for v in t.positions]
        msg.velocity = [float(v) for v in t.velocities]
        self.joint_pub.publish(msg)

    def publish_diagnostics(self):
        status = DiagnosticStatus()
        status.name = 'rlp_driver: board link'
        status.hardware_id = self.port
        t = self.telemetry
        now = time.monotonic()
        recent_fault = now - self.gate.last_fault_at < FAULT_REPORT_S
        if self.state != UP:
            status.level = DiagnosticStatus.ERROR
            status.message = f'link {self.state}: {self.status}'
        elif self.gate.fault or recent_fault:
            status.level = DiagnosticStatus.ERROR
            status.message = f'connected, laser fault: {self.gate.fault or self.gate.last_fault}'
        elif t is not None and t.faults & P.FAULT_WATCHDOG:
            status.level = DiagnosticStatus.OK
            status.message = 'connected, idle (board watchdog holding, laser off)'
        else:
            status.level = DiagnosticStatus.OK
            status.message = f'connected, laser {"on" if t is not None and t.laser else "off"}'
        values = {
            'link': self.state,
            'port': self.port,
            'baud': self.baud,
            'protocol_version': P.PROTOCOL_VERSION,
            'board_protocol_version': self.hello.protocol_version if self.hello else '',
            'firmware_version': '.'.join(map(str, self.hello.firmware_version)) if self.hello else '',
            'host_crc_errors': self.link.decoder.crc_errors,
            'host_framing_errors': self.link.decoder.framing_errors,
            'host_rejected_frames': self.link.decoder.rejected,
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
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [status]
        self.diag_pub.publish(msg)

    def destroy_node(self):
        # Leave the board safe when we go: laser off, then let its watchdog hold the joints.
        if self.state == UP:
            try:
                self.link.send(P.Laser(False))
            except LinkError:
                pass
        self.link.close()
        super().destroy_node()


def main(args=None):
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = DriverNode()
        except ValueError as e:       # a bad parameter: one clear line, not a traceback
            print(f'driver_node: {e}', file=sys.stderr)
            return 2
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
