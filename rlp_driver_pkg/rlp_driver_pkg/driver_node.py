"""driver_node: the ROS side of the pan-tilt board.

    /rlp/joint_command (sensor_msgs/JointState) --> JOINT_TARGETS --> board
        (one stamped a watchdog period or more from the node's clock is stale: laser off)
    /rlp/laser (std_msgs/Bool)                  --> LASER         --> board
    /joint_states (sensor_msgs/JointState)      <-- TELEMETRY     <-- board
    /diagnostics (diagnostic_msgs/DiagnosticArray): link, versions, error counters, watchdog
    /rlp/start (std_srvs/Trigger): starts a tracing episode; the driver has nothing to reset,
        it publishes /rlp/episode (std_msgs/Header: stamp = now, frame_id = the episode
        number 1, 2, ...; reliable, transient local, depth 1) for perception_node and
        policy_node, which then use camera frames stamped at or after that stamp

All serial work happens in one timer callback, without blocking; the link's state machine
and the laser safety rule live in board_link.py (BoardConnection), this node only turns
messages into its calls and its results into messages.
"""
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from rlp_description import kinematics as K
from rlp_description import topics as T
from rlp_description.commands import WATCHDOG_S
from rlp_description.node_main import run
from rlp_description.qos import DEFAULT_DEPTH, EPISODE_QOS
from rlp_description.stamps import stamp_ns

from .board_link import BoardConnection
from .serial_link import BoardLink


class DriverNode(Node):

    def __init__(self, **kwargs):
        super().__init__('driver_node', **kwargs)
        self.port = self.declare_parameter('port', '/dev/ttyUSB0').value
        self.baud = self.declare_parameter('baud', 115200).value
        self.joint_names = list(self.declare_parameter('joint_names', list(K.JOINT_NAMES)).value)
        mins = list(self.declare_parameter('joint_min', [float(lo) for lo, _ in K.JOINT_LIMITS]).value)
        maxs = list(self.declare_parameter('joint_max', [float(hi) for _, hi in K.JOINT_LIMITS]).value)
        watchdog_s = self.declare_parameter('watchdog_ms', round(WATCHDOG_S * 1000)).value / 1000.0
        timing = dict(
            backoff_min_s=self.declare_parameter('reconnect_min_s', 0.25).value,
            backoff_max_s=self.declare_parameter('reconnect_max_s', 4.0).value,
            handshake_timeout_s=self.declare_parameter('handshake_timeout_s', 1.5).value,
            silence_timeout_s=self.declare_parameter('telemetry_timeout_s', 0.5).value)
        poll_hz = self.declare_parameter('poll_hz', 200.0).value
        if not (len(mins) == len(maxs) == len(self.joint_names)) or any(lo > hi for lo, hi in zip(mins, maxs)):
            raise ValueError(f'joint_min/joint_max need one value per joint in {self.joint_names}, min <= max')
        if not 0.0 < watchdog_s <= WATCHDOG_S:     # shorter than the board's, never longer
            raise ValueError(f'watchdog_ms must be in (0, {WATCHDOG_S * 1000:g}], got {watchdog_s * 1000:g}')
        if not 1.0 <= poll_hz <= 2000.0:
            raise ValueError(f'poll_hz must be in [1, 2000], got {poll_hz:g}')
        self.board = BoardConnection(BoardLink(self.port, self.baud), self.joint_names,
                                     list(zip(mins, maxs)), self.get_logger(),
                                     watchdog_s=watchdog_s, **timing)
        self.episode = 0

        self.joint_pub = self.create_publisher(JointState, T.JOINT_STATES, DEFAULT_DEPTH)
        self.diag_pub = self.create_publisher(DiagnosticArray, T.DIAGNOSTICS, DEFAULT_DEPTH)
        self.episode_pub = self.create_publisher(Header, T.EPISODE, EPISODE_QOS)
        self.create_subscription(JointState, T.JOINT_COMMAND, self.on_joint_command, DEFAULT_DEPTH)
        self.create_subscription(Bool, T.LASER, self.on_laser, DEFAULT_DEPTH)
        self.create_service(Trigger, T.START, self.on_start)
        self.create_timer(1.0 / poll_hz, self.poll)
        self.create_timer(1.0, self.publish_diagnostics)
        self.get_logger().info(f'driving the board on {self.port} at {self.baud} baud')

    def on_joint_command(self, msg):
        stamp = stamp_ns(msg.header.stamp)
        age_s = (self.get_clock().now().nanoseconds - stamp) / 1e9 if stamp else None
        self.board.command(list(msg.name), list(msg.position), time.monotonic(), age_s=age_s)

    def on_laser(self, msg):
        self.board.request_laser(bool(msg.data), time.monotonic())

    def on_start(self, request, response):
        # The real scene needs no reset; the stamp tells perception which frames are new.
        self.episode += 1
        self.episode_pub.publish(Header(stamp=self.get_clock().now().to_msg(),
                                        frame_id=str(self.episode)))
        response.success = True
        response.message = f'episode {self.episode} started (board link {self.board.state})'
        self.get_logger().info(response.message)
        return response

    def poll(self):
        for telemetry in self.board.poll(time.monotonic()):
            msg = JointState()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.name = list(self.joint_names)
            msg.position = [float(v) for v in telemetry.positions]
            msg.velocity = [float(v) for v in telemetry.velocities]
            self.joint_pub.publish(msg)

    def publish_diagnostics(self):
        now = time.monotonic()
        ok, message = self.board.health(now)
        status = DiagnosticStatus(name='rlp_driver: board link', hardware_id=self.port, message=message,
                                  level=DiagnosticStatus.OK if ok else DiagnosticStatus.ERROR)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in self.board.values(now).items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    def destroy_node(self):
        self.board.close()       # laser off, then the board's watchdog holds the joints
        super().destroy_node()


def main(args=None):
    return run(DriverNode, args, error_prefix='driver_node: ')


if __name__ == '__main__':
    sys.exit(main())
