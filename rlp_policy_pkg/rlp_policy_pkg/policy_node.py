"""policy_node: the tracing policy on the ROS 2 graph (DESIGN.md sections 2, 6 and 8).

    /prr/image          sensor_msgs/Image rgb8 96 x 96 (I_reduce from perception_node) in
    /joint_states       sensor_msgs/JointState in: the joints at an episode's start give x^d_0
    /rlp/joint_command  sensor_msgs/JointState out: pan_joint, tilt_joint target positions
    /rlp/laser          std_msgs/Bool out: True only while an episode runs
    /policy/target      geometry_msgs/PointStamped out: the desired point x^d in rlp_base
    /policy/start       std_srvs/Trigger: start an episode now
    /rlp/episode        std_msgs/Header in (reliable, transient local): a new frame_id (the
                        episode number) starts an episode, and images stamped before its
                        stamp are ignored (they show the old scene), so one publisher
                        (sim_node or driver_node, on /rlp/start) starts the whole graph

An episode: the policy's memory is cleared; on the first image, x^d_0 is put on the current
beam 0.8 m out (as in training); every image then gives one action, x^d += eta * clip(d),
and IK gives the joint command, all stamped with the image's stamp. After `episode_frames`
images (256) the episode ends and the laser goes off. Images of the wrong encoding or size
are counted, logged (rate-limited) and skipped.

Safety (docs/safety.md): /rlp/laser true goes out only beside a finite joint command. A bad
image, a non-finite action or command switches the laser off for that frame (counted in
`unsafe`, logged rate-limited); /joint_states with NaN/inf positions are ignored, and an
episode whose start has no good joint states waits for them rather than command NaN.

Parameters: policy ('rl', the default: the trained model; or 'servo', the training-free
baseline, see results/README.md), model (checkpoint path; '' = the shipped model), device
('cpu' or 'cuda'),
deterministic (True: the Gaussian's mean), episode_frames (256; 0 = no limit). A model that
is missing or cannot be loaded is a one-line error at start-up (exit code 2).
"""
import collections
import sys

import numpy as np
import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from rlp_sim_pkg import kinematics as K

from .actions import IMAGE_SIZE, initial_target, integrate, joint_targets
from .policies import load_policy

DEFAULT_POLICY = 'rl'          # the shipped model; 'servo' is the baseline
EPISODE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
LOG_PERIOD_S = 2.0

EPISODE_MAX_AHEAD_S = 5.0    # clock skew allowed for an /rlp/episode stamp


class PolicyNode(Node):

    def __init__(self, **kwargs):
        super().__init__('policy_node', **kwargs)
        policy = self.declare_parameter('policy', DEFAULT_POLICY).value
        model = self.declare_parameter('model', '').value
        device = self.declare_parameter('device', 'cpu').value
        deterministic = self.declare_parameter('deterministic', True).value
        self.episode_frames = self.declare_parameter('episode_frames', 256).value
        if not isinstance(self.episode_frames, int) or self.episode_frames < 0:
            raise ValueError(f'episode_frames must be an integer >= 0 (0: no limit), got {self.episode_frames!r}')
        if policy not in ('rl', 'servo'):
            raise ValueError(f"policy must be 'rl' or 'servo', got {policy!r}")
        if device not in ('cpu', 'cuda') and not str(device).startswith('cuda:'):
            raise ValueError(f"device must be 'cpu' or 'cuda', got {device!r}")
        if policy == 'rl':
            import torch
            torch.set_num_threads(1)   # batch-1 inference: a second thread only adds jitter
        # ValueError (one line) when the model is missing or does not load
        self.policy = load_policy('servo' if policy == 'servo' else (model or 'rl'),
                                  device, bool(deterministic))

        self.active = False          # an episode is running
        self.first = False           # the next image is the episode's first
        self.frames = 0
        self.episodes = 0
        self.xd = None               # x^d in rlp_base
        self.joints = None           # latest (pan, tilt) from /joint_states
        self.joints_stamp = None     # and its header stamp (ns)
        self._held = None            # an episode's first image, waiting for its joints
        self.images_received = 0                 # every /prr/image, used or not
        self.episode_messages = 0                # every /rlp/episode, new or not
        self.dropped = collections.Counter()     # reason -> images skipped
        self.unsafe = collections.Counter()      # reason -> frames with the laser kept off
        self._last_episode_id = None
        self._episode_stamp = None   # ns; images stamped before it are from the old scene

        self.command_pub = self.create_publisher(JointState, '/rlp/joint_command', 10)
        self.laser_pub = self.create_publisher(Bool, '/rlp/laser', 10)
        self.target_pub = self.create_publisher(PointStamped, '/policy/target', 10)
        self.create_subscription(Image, '/prr/image', self.on_image, 10)
        self.create_subscription(JointState, '/joint_states', self.on_joint_states, 10)
        self.create_subscription(Header, '/rlp/episode', self.on_episode, EPISODE_QOS)
        self.create_service(Trigger, '/policy/start', self.on_start)
        self.laser_pub.publish(Bool(data=False))        # safe default: off until an episode
        self.get_logger().info(f'policy_node: {self.policy.name} policy on {device}; '
                               'waiting for /policy/start or /rlp/episode')

    # ---- episodes -------------------------------------------------------------------------
    def start_episode(self):
        self.policy.reset(1)
        self.active, self.first, self.frames, self._held = True, True, 0, None
        self.episodes += 1

    def end_episode(self):
        self.active = False
        self.laser_pub.publish(Bool(data=False))

    def on_start(self, request, response):
        self.start_episode()
        response.success = True
        response.message = f'episode {self.episodes}: the next /prr/image is its first frame'
        return response

    def on_episode(self, msg):
        self.episode_messages += 1
        ahead_s = (_ns(msg.stamp) - self.get_clock().now().nanoseconds) / 1e9
        if ahead_s > EPISODE_MAX_AHEAD_S:
            # Frames stamped before it would all be dropped: the graph would stall silently.
            self.get_logger().warning(
                f'ignored /rlp/episode {msg.frame_id!r}: stamped {ahead_s:.1f} s ahead of this '
                f'node\'s clock (at most {EPISODE_MAX_AHEAD_S:g} s allowed)', throttle_duration_sec=2.0)
            return
        if msg.frame_id != self._last_episode_id:
            self._last_episode_id = msg.frame_id
            self._episode_stamp = _ns(msg.stamp)
            self.start_episode()

    def on_joint_states(self, msg):
        names = list(msg.name)
        try:
            joints = np.array([msg.position[names.index(n)] for n in K.JOINT_NAMES], float)
        except (ValueError, IndexError):
            return                    # not our joints, or no positions
        if not np.all(np.isfinite(joints)):
            self.unsafe['joint_states'] += 1
            self.get_logger().warning(f'ignored /joint_states: non-finite positions {joints.tolist()}',
                                      throttle_duration_sec=LOG_PERIOD_S)
            return
        self.joints = joints
        self.joints_stamp = _ns(msg.header.stamp)
        if self._held is not None and self.joints_stamp >= _ns(self._held.header.stamp):
            held, self._held = self._held, None
            self.on_image(held)

    # ---- images -------------------------------------------------------------------------
    def on_image(self, msg):
        self.images_received += 1
        if not self.active:
            return
        if self._episode_stamp is not None and _ns(msg.header.stamp) < self._episode_stamp:
            return                    # taken before the episode began
        reason = _bad_image(msg)
        if reason:
            self.dropped[reason.split(':')[0]] += 1
            self.get_logger().warning(f'skipped a /prr/image, laser off: {reason}',
                                      throttle_duration_sec=LOG_PERIOD_S)
            self.laser_pub.publish(Bool(data=False))
            return
        obs = np.frombuffer(bytes(msg.data), np.uint8).reshape(
            IMAGE_SIZE, IMAGE_SIZE, 3).transpose(2, 0, 1)[None]
        start = self.first
        if start:
            # x^d_0 needs the joints of this very frame: the sim stamps /joint_states like
            # the image, but the two topics may arrive in either order. Hold the image for
            # them; a second image (clocks that differ, as on hardware) takes the latest.
            # With no good joint states at all, wait for them (holding the latest image).
            fresh = self.joints_stamp is not None and \
                self.joints_stamp >= _ns(msg.header.stamp)
            if not fresh and (self._held is None or self.joints is None):
                if self._held is not None:
                    self.get_logger().warning('episode start waits for valid /joint_states',
                                              throttle_duration_sec=LOG_PERIOD_S)
                self._held = msg
                return
            self._held = None
            self.first = False
            self.xd = initial_target(self.joints)
            if self.policy.uses_tau_step:       # an SDC policy first sees the blank tau step
                self.policy.act(np.zeros_like(obs), _info(True, True))
        action = self.policy.act(obs, _info(start and not self.policy.uses_tau_step, False))[0]
        self.frames += 1
        xd = integrate(self.xd, action)
        pan, tilt = joint_targets(xd)
        if not np.all(np.isfinite(action)):
            self.keep_laser_off('action', f'non-finite action {action.tolist()}')
        elif not np.all(np.isfinite([pan, tilt, *xd])):
            self.keep_laser_off('command', f'non-finite command {[pan, tilt]} for x^d {xd.tolist()}')
        else:
            self.xd = xd
            self.publish(msg.header, float(pan), float(tilt))
        if self.episode_frames and self.frames >= self.episode_frames:
            self.end_episode()

    def keep_laser_off(self, reason, detail):
        """This frame gets no command, and the laser goes off (docs/safety.md)."""
        self.unsafe[reason] += 1
        self.get_logger().warning(f'laser off for this frame: {detail}',
                                  throttle_duration_sec=LOG_PERIOD_S)
        self.laser_pub.publish(Bool(data=False))

    def publish(self, header, pan, tilt):
        command = JointState()
        command.header.stamp = header.stamp
        command.name = list(K.JOINT_NAMES)
        command.position = [pan, tilt]
        self.command_pub.publish(command)
        self.laser_pub.publish(Bool(data=True))
        target = PointStamped()
        target.header.stamp = header.stamp
        target.header.frame_id = 'rlp_base'
        target.point.x, target.point.y, target.point.z = (float(v) for v in self.xd)
        self.target_pub.publish(target)

    def destroy_node(self):
        try:
            self.laser_pub.publish(Bool(data=False))
        except Exception:       # the context may already be shut down
            pass
        super().destroy_node()


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _info(episode_start, tau_step):
    return {'episode_start': np.array([episode_start]), 'tau_step': np.array([tau_step])}


def _bad_image(msg):
    """Why an image cannot be the policy's observation, or None."""
    if msg.encoding != 'rgb8':
        return f"encoding: {msg.encoding!r}, expected 'rgb8'"
    if (msg.width, msg.height) != (IMAGE_SIZE, IMAGE_SIZE):
        return f'size: {msg.width} x {msg.height}, expected {IMAGE_SIZE} x {IMAGE_SIZE}'
    if msg.step != 3 * IMAGE_SIZE or len(msg.data) != 3 * IMAGE_SIZE * IMAGE_SIZE:
        return f'data: step {msg.step} and {len(msg.data)} bytes do not fit 96 x 96 rgb8'
    return None


def main(args=None):
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = PolicyNode()
        except ValueError as e:       # a bad parameter: one clear line, not a traceback
            print(f'policy_node: error: {e}', file=sys.stderr)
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
