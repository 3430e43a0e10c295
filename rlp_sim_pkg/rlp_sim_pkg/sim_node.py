"""sim_node: the simulated RLP and camera on the ROS 2 graph (docs/design.md section 2).

Publishes /camera/image_raw (rgb8, sensor-data QoS) and /joint_states each frame; follows
/rlp/joint_command (JointState: both joints by name, or two positions in joint order; clamped
to the joint limits) and /rlp/laser (Bool) under the board's safety rule (docs/safety.md,
sim_laser.py): the simulated laser is on only while valid commands keep coming within the
watchdog period (200 ms of simulated time, 4 frames); a bad or stale command switches it off
until a new /rlp/laser true follows fresh commands. A command answers the frame whose stamp it
carries (policy_node stamps each with its image's): one answering a frame too old to keep the
next one lit (3 or more frames before the last) is stale, refused though it arrived just now.
An unstamped command, or one stamped after the last frame, answers the last frame (its
arrival).

/rlp/start (std_srvs/Trigger) begins an episode: a new scene drawn with the current
parameters and the `seed` parameter if it was set since the last start (the first start uses
it too), else the previous episode's seed + 1. After the reset it publishes /rlp/episode
(std_msgs/Header: stamp = now, frame_id = the episode number 1, 2, ...; reliable,
transient local, depth 1), which starts the episode in perception_node and policy_node:
every camera frame stamped at or after it shows the new scene, the first one a frame period
after it.

Parameters (node_params.py): pattern (name, superformula:... or PNG path; parsed once when
set), tau [0, 1], seed (>= 0), rate (frames per wall-clock second in [0.1, 1000]; each frame
is 1/20 s of simulated time, so 20 is real time), image_width, image_height, renderer
(pybullet | fast). pattern, tau, size and renderer apply from the next /rlp/start; rate
applies at once.
"""
import collections
import sys

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from rlp_description import kinematics as K
from rlp_description import topics as T
from rlp_description.commands import BadCommand, joint_targets
from rlp_description.image_msgs import encode
from rlp_description.node_main import run
from rlp_description.qos import DEFAULT_DEPTH, EPISODE_QOS, SENSOR_QOS
from rlp_description.stamps import stamp_ns

from .node_params import DEFAULTS, check_parameter, load_pattern
from .sim_laser import FRAME_S, WATCHDOG_FRAMES, SimLaser
from .world import World


class SimNode(Node):

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        for name, value in DEFAULTS.items():
            self.declare_parameter(name, value)
        for name in DEFAULTS.keys() - {'pattern'}:
            reason = check_parameter(name, self.get_parameter(name).value)
            if reason:
                raise ValueError(reason)
        # Parsed (a PNG read) once, when set: /rlp/start never reads a file again.
        self._pattern = load_pattern(self.get_parameter('pattern').value)
        self._seed_given = True
        self._episode_seed = None
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.image_pub = self.create_publisher(Image, T.CAMERA_IMAGE, SENSOR_QOS)
        self.joint_pub = self.create_publisher(JointState, T.JOINT_STATES, DEFAULT_DEPTH)
        self.episode_pub = self.create_publisher(Header, T.EPISODE, EPISODE_QOS)
        self.create_subscription(JointState, T.JOINT_COMMAND, self._on_command, DEFAULT_DEPTH)
        self.create_subscription(Bool, T.LASER, self._on_laser, DEFAULT_DEPTH)
        self.create_service(Trigger, T.START, self._on_start)

        self.world = None
        self.episode = 0            # /rlp/start calls so far; the scene at start-up is episode 0
        self.frames = 0             # frames published so far: the simulated clock
        # (stamp ns, frame) of the frames whose commands still keep the next frame lit
        self._recent = collections.deque(maxlen=WATCHDOG_FRAMES - 1)
        self.stale_commands = 0
        self.laser = SimLaser()
        self._new_episode()
        self._seed_given = True     # the start-up scene is no episode: the first /rlp/start uses `seed`
        self.timer = None
        self._start_timer(self.get_parameter('rate').value)
        self.get_logger().info(
            f'sim_node: {self.world.renderer} renderer, {self.world.width}x{self.world.height} '
            f'at {self.get_parameter("rate").value:g} frames/s; pattern '
            f'{self.get_parameter("pattern").value!r}, tau {self.world.scene.tau:g}')

    # ---- episodes -----------------------------------------------------------------------
    def _new_episode(self):
        par = {n: self.get_parameter(n).value for n in DEFAULTS}
        size = (par['image_width'], par['image_height'], par['renderer'])
        if self.world is None or (self.world.width, self.world.height,
                                  self.world.renderer) != size:
            if self.world is not None:
                self.world.close()
            self.world = World(*size)
        if self._seed_given or self._episode_seed is None:
            self._episode_seed = par['seed']
        else:
            self._episode_seed += 1
        self._seed_given = False
        self.frame = self.world.reset(self._episode_seed, float(par['tau']), self._pattern)
        self.targets = self.frame.joints.copy()
        self.laser.reset()
        return par

    def _on_start(self, request, response):
        par = self._new_episode()
        self.episode += 1
        # Stamped after the reset: every frame stamped from now on shows the new scene.
        self.episode_pub.publish(Header(stamp=self.get_clock().now().to_msg(),
                                        frame_id=str(self.episode)))
        # The first frame a full period later, not at once (a reset takes longer than a
        # period): /rlp/episode (reliable) then reaches perception_node and policy_node
        # before the new scene's first frame, which travels on another topic.
        self._start_timer(self.get_parameter('rate').value)
        response.success = True
        response.message = (f'episode {self.episode} started: seed {self._episode_seed}, '
                            f'tau {par["tau"]:g}, pattern {par["pattern"]}')
        self.get_logger().info(response.message)
        return response

    def _on_set_parameters(self, params):
        pattern = None
        for p in params:
            if p.name == 'pattern':
                try:
                    pattern = load_pattern(p.value)
                except ValueError as e:
                    return SetParametersResult(successful=False, reason=str(e))
                continue
            reason = check_parameter(p.name, p.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        if pattern is not None:
            self._pattern = pattern
        for p in params:
            if p.name == 'seed':
                self._seed_given = True
            elif p.name == 'rate':
                self._start_timer(p.value)
        return SetParametersResult(successful=True)

    def _start_timer(self, rate):
        if self.timer is not None:
            self.timer.cancel()
            self.destroy_timer(self.timer)
        self.timer = self.create_timer(1.0 / rate, self._tick)

    # ---- commands -----------------------------------------------------------------------
    def _on_command(self, msg):
        try:
            targets, _ = joint_targets(list(msg.name), list(msg.position), K.JOINT_NAMES, K.JOINT_LIMITS)
        except BadCommand as e:
            self.get_logger().warning(f'ignored /rlp/joint_command, laser off: {e}',
                                      throttle_duration_sec=2.0)
            self.laser.reject()
            return
        frame = self._answered_frame(msg.header.stamp)
        if frame is None:
            self.stale_commands += 1
            self.get_logger().warning(
                f'ignored /rlp/joint_command, laser off: it answers a frame '
                f'{WATCHDOG_FRAMES - 1} or more frames before the last', throttle_duration_sec=2.0)
            self.laser.reject()
            return
        self.targets = np.array(targets)
        self.laser.command(frame)

    def _answered_frame(self, stamp):
        """The newest frame stamped at or before `stamp`; the last frame for an unstamped
        command or one stamped after it; None for one older than the recent frames (stale)."""
        t = stamp_ns(stamp)
        if t == 0 or not self._recent or t >= self._recent[-1][0]:
            return self.frames
        for frame_stamp, frame in reversed(self._recent):
            if frame_stamp <= t:
                return frame
        return None

    def _on_laser(self, msg):
        self.laser.request(msg.data, self.frames)

    # ---- frames -------------------------------------------------------------------------
    def _tick(self):
        trips = self.laser.watchdog_trips
        self.frame = self.world.step(self.targets, self.laser.next_frame(self.frames))
        if self.laser.watchdog_trips > trips:
            self.get_logger().warning(
                f'no valid /rlp/joint_command for {WATCHDOG_FRAMES * FRAME_S * 1000:.0f} ms '
                'of simulated time: laser off', throttle_duration_sec=2.0)
        self.frames += 1
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=T.CAMERA_FRAME)
        self.image_pub.publish(encode(self.frame.image, header))
        self._recent.append((stamp_ns(header.stamp), self.frames))
        js = JointState(header=Header(stamp=header.stamp), name=list(K.JOINT_NAMES))
        js.position = [float(v) for v in self.frame.joints]
        js.velocity = [float(v) for v in self.frame.velocities]
        self.joint_pub.publish(js)

    def destroy_node(self):
        if self.world is not None:
            self.world.close()
            self.world = None
        super().destroy_node()


def main(args=None):
    return run(SimNode, args, error_prefix='sim_node: error: ')


if __name__ == '__main__':
    sys.exit(main())
