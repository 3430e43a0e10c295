"""policy_node: the tracing policy on the ROS 2 graph (docs/design.md sections 2, 6 and 8).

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

An episode (tracer.py): the policy's memory is cleared; on the first image, x^d_0 is put on
the current beam 0.8 m out (as in training); every image then gives one action, x^d += eta *
clip(d), and IK gives the joint command, all stamped with the image's stamp. After
`episode_frames` images (256) the episode ends and the laser goes off. Images of the wrong
encoding or size are counted, logged (rate-limited) and skipped.

Safety (docs/safety.md): /rlp/laser true goes out only beside a finite joint command. A bad
image, a non-finite action or command switches the laser off for that frame (counted in
`unsafe`, logged rate-limited); /joint_states with NaN/inf positions are ignored, and an
episode whose start has no good joint states waits for them rather than command NaN.

Parameters: policy ('rl', the default: the trained model; or 'servo', the training-free
baseline, see results/README.md), model (checkpoint path; '' = the shipped model), device
('cpu' or 'cuda'), deterministic (True: the Gaussian's mean), episode_frames (256; 0 = no
limit). A model that is missing or cannot be loaded is a one-line error at start-up (exit 2).
"""
import collections
import sys

import numpy as np
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from rlp_description import kinematics as K
from rlp_description import topics as T
from rlp_description.episodes import EPISODE_FRAMES, EpisodeFollower, FutureEpisode
from rlp_description.node_main import run
from rlp_description.qos import DEFAULT_DEPTH, EPISODE_QOS
from rlp_description.stamps import stamp_ns

from .observation import joint_positions, observation, unfit_image
from .policies import policy_from_parameters
from .tracer import Tracer

DEFAULT_POLICY = 'rl'          # the shipped model; 'servo' is the baseline
LOG_PERIOD_S = 2.0


class PolicyNode(Node):

    def __init__(self, **kwargs):
        super().__init__('policy_node', **kwargs)
        policy = self.declare_parameter('policy', DEFAULT_POLICY).value
        model = self.declare_parameter('model', '').value
        device = self.declare_parameter('device', 'cpu').value
        deterministic = self.declare_parameter('deterministic', True).value
        episode_frames = self.declare_parameter('episode_frames', EPISODE_FRAMES).value
        if not isinstance(episode_frames, int) or episode_frames < 0:
            raise ValueError(f'episode_frames must be an integer >= 0 (0: no limit), got {episode_frames!r}')
        self.tracer = Tracer(policy_from_parameters(policy, model, device, deterministic), episode_frames)

        self.joints = None           # latest (pan, tilt) from /joint_states
        self.joints_stamp = None     # and its header stamp (ns)
        self._held = None            # an episode's first image, waiting for its joints
        self.images_received = 0                 # every /prr/image, used or not
        self.episode_messages = 0                # every /rlp/episode, new or not
        self.dropped = collections.Counter()     # reason -> images skipped
        self.unsafe = collections.Counter()      # reason -> frames with the laser kept off
        self.episode = EpisodeFollower()         # images stamped before it show the old scene

        self.command_pub = self.create_publisher(JointState, T.JOINT_COMMAND, DEFAULT_DEPTH)
        self.laser_pub = self.create_publisher(Bool, T.LASER, DEFAULT_DEPTH)
        self.target_pub = self.create_publisher(PointStamped, T.POLICY_TARGET, DEFAULT_DEPTH)
        self.create_subscription(Image, T.PRR_IMAGE, self.on_image, DEFAULT_DEPTH)
        self.create_subscription(JointState, T.JOINT_STATES, self.on_joint_states, DEFAULT_DEPTH)
        self.create_subscription(Header, T.EPISODE, self.on_episode, EPISODE_QOS)
        self.create_service(Trigger, T.POLICY_START, self.on_start)
        self.laser_pub.publish(Bool(data=False))        # safe default: off until an episode
        self.get_logger().info(f'policy_node: {self.tracer.policy.name} policy on {device}; '
                               'waiting for /policy/start or /rlp/episode')

    # ---- episodes -------------------------------------------------------------------------
    def start_episode(self):
        self.tracer.start()
        self._held = None

    def on_start(self, request, response):
        self.start_episode()
        response.success = True
        response.message = f'episode {self.tracer.episodes}: the next /prr/image is its first frame'
        return response

    def on_episode(self, msg):
        self.episode_messages += 1
        try:
            if self.episode.update(msg, self.get_clock().now().nanoseconds):
                self.start_episode()
        except FutureEpisode as e:
            self.get_logger().warning(str(e), throttle_duration_sec=LOG_PERIOD_S)

    def on_joint_states(self, msg):
        joints = joint_positions(msg)
        if joints is None:
            return                    # not our joints, or no positions
        if not np.all(np.isfinite(joints)):
            self.unsafe['joint_states'] += 1
            self.get_logger().warning(f'ignored /joint_states: non-finite positions {joints.tolist()}',
                                      throttle_duration_sec=LOG_PERIOD_S)
            return
        self.joints = joints
        self.joints_stamp = stamp_ns(msg.header.stamp)
        if self._held is not None and self.joints_stamp >= stamp_ns(self._held.header.stamp):
            held, self._held = self._held, None
            self.on_image(held)

    # ---- images -------------------------------------------------------------------------
    def on_image(self, msg):
        self.images_received += 1
        if not self.tracer.active or self.episode.is_stale(msg.header.stamp):
            return                    # no episode, or taken before it began
        reason = unfit_image(msg)
        if reason:
            self.dropped[reason.split(':')[0]] += 1
            self.get_logger().warning(f'skipped a /prr/image, laser off: {reason}',
                                      throttle_duration_sec=LOG_PERIOD_S)
            self.laser_pub.publish(Bool(data=False))
            return
        if self.tracer.first and self._hold_for_joints(msg):
            return
        self._held = None
        command, unsafe = self.tracer.step(observation(msg), self.joints)
        if unsafe:
            self.keep_laser_off(*unsafe)
        else:
            self.publish(msg.header, *command)
        if not self.tracer.active:          # the episode's last frame
            self.laser_pub.publish(Bool(data=False))

    def _hold_for_joints(self, msg):
        """x^d_0 needs the joints of this very frame: the sim stamps /joint_states like the
        image, but the two topics may arrive in either order. Holds the image for them (True);
        a second image (clocks that differ, as on hardware) takes the latest. With no good
        joint states at all, it waits for them (holding the latest image)."""
        fresh = self.joints_stamp is not None and self.joints_stamp >= stamp_ns(msg.header.stamp)
        if fresh or (self._held is not None and self.joints is not None):
            return False
        if self._held is not None:
            self.get_logger().warning('episode start waits for valid /joint_states',
                                      throttle_duration_sec=LOG_PERIOD_S)
        self._held = msg
        return True

    def keep_laser_off(self, reason, detail):
        """This frame gets no command, and the laser goes off (docs/safety.md)."""
        self.unsafe[reason] += 1
        self.get_logger().warning(f'laser off for this frame: {detail}',
                                  throttle_duration_sec=LOG_PERIOD_S)
        self.laser_pub.publish(Bool(data=False))

    def publish(self, header, pan, tilt):
        stamp = header.stamp
        self.command_pub.publish(JointState(header=Header(stamp=stamp), name=list(K.JOINT_NAMES),
                                            position=[pan, tilt]))
        self.laser_pub.publish(Bool(data=True))
        target = PointStamped(header=Header(stamp=stamp, frame_id=T.BASE_FRAME))
        target.point.x, target.point.y, target.point.z = (float(v) for v in self.tracer.xd)
        self.target_pub.publish(target)

    def destroy_node(self):
        try:
            self.laser_pub.publish(Bool(data=False))
        except Exception:       # the context may already be shut down
            pass
        super().destroy_node()


def main(args=None):
    return run(PolicyNode, args, error_prefix='policy_node: error: ')


if __name__ == '__main__':
    sys.exit(main())
