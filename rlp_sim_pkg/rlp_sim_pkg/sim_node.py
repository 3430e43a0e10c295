"""sim_node: the simulated RLP and camera on the ROS 2 graph (DESIGN.md section 2).

Publishes /camera/image_raw (rgb8, sensor-data QoS) and /joint_states each frame; follows
/rlp/joint_command (JointState: both joints by name, or two positions in joint order; clamped
to the joint limits) and /rlp/laser (Bool) under the board's safety rule (docs/safety.md):
the simulated laser is on only while valid commands keep coming within the watchdog period
(WATCHDOG_FRAMES frames of simulated time, 200 ms); a bad or stale command switches it off
until a new /rlp/laser true follows fresh commands.

/rlp/start (std_srvs/Trigger) begins an episode: a new scene drawn with the current
parameters and the `seed` parameter if it was set since the last start (the first start uses
it too), else the previous episode's seed + 1. After the reset it publishes /rlp/episode
(std_msgs/Header: stamp = now, frame_id = the episode number 1, 2, ...; reliable,
transient local, depth 1), which starts the episode in perception_node and policy_node:
every camera frame stamped at or after it shows the new scene, the first one a frame period
after it.

Parameters: pattern (name, superformula:... or PNG path; parsed once when set), tau [0, 1],
seed (>= 0), rate (frames per wall-clock second in [0.1, 1000]; each frame is 1/20 s of
simulated time, so 20 is real time), image_width, image_height, renderer (pybullet | fast). pattern, tau, size and
renderer apply from the next /rlp/start; rate applies at once.
"""
import array
import math
import sys

import numpy as np
import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from . import kinematics as K
from . import patterns as P
from .world import RENDERERS, World

MAX_IMAGE_SIDE = 1024
FRAME_S = 0.05           # simulated time per frame (20 Hz control)
# The board's 200 ms watchdog, counted in simulated frames so that it holds at any `rate`:
# a command answering frame n keeps the laser on in frames n+1 .. n+3, frame n+4 is dark.
WATCHDOG_FRAMES = 4
# /rlp/episode: latched, so a node that joins late still learns the current episode.
EPISODE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


MIN_RATE, MAX_RATE = 0.1, 1000.0       # frames per wall-clock second


def load_pattern(value):
    """The Pattern of a `pattern` parameter; ValueError (with the reason) for any bad value."""
    try:
        return P.resolve(value)
    except (ValueError, TypeError, OverflowError, MemoryError) as e:
        raise ValueError(str(e) or type(e).__name__) from None


def check_parameter(name, value):
    """None if `value` is acceptable for parameter `name`, else the reason."""
    if name == 'pattern':
        try:
            load_pattern(value)
        except ValueError as e:
            return str(e)
    elif name == 'tau':
        if not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
            return f'tau must be a number in [0, 1], got {value!r}'
    elif name == 'seed':
        if not isinstance(value, int) or value < 0:
            return f'seed must be an integer >= 0, got {value!r}'
    elif name == 'rate':
        if not isinstance(value, (int, float)) or not MIN_RATE <= value <= MAX_RATE:
            return f'rate must be in [{MIN_RATE:g}, {MAX_RATE:g}] frames/s, got {value!r}'
    elif name in ('image_width', 'image_height'):
        if not isinstance(value, int) or not 8 <= value <= MAX_IMAGE_SIDE:
            return f'{name} must be an integer in [8, {MAX_IMAGE_SIDE}], got {value!r}'
    elif name == 'renderer':
        if value not in RENDERERS:
            return f'renderer must be one of {", ".join(RENDERERS)}, got {value!r}'
    return None


class SimNode(Node):

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        defaults = dict(pattern='circle', tau=0.0, seed=0, rate=20.0, image_width=96,
                        image_height=96, renderer='pybullet')
        for name, value in defaults.items():
            self.declare_parameter(name, value)
        for name in defaults.keys() - {'pattern'}:
            reason = check_parameter(name, self.get_parameter(name).value)
            if reason:
                raise ValueError(reason)
        # Parsed (a PNG read) once, when set: /rlp/start never reads a file again.
        self._pattern = load_pattern(self.get_parameter('pattern').value)
        self._seed_given = True
        self._episode_seed = None
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.image_pub = self.create_publisher(Image, '/camera/image_raw', qos_profile_sensor_data)
        self.joint_pub = self.create_publisher(JointState, '/joint_states', 10)
        self.create_subscription(JointState, '/rlp/joint_command', self._on_command, 10)
        self.create_subscription(Bool, '/rlp/laser', self._on_laser, 10)
        self.episode_pub = self.create_publisher(Header, '/rlp/episode', EPISODE_QOS)
        self.create_service(Trigger, '/rlp/start', self._on_start)

        self.world = None
        self.episode = 0            # /rlp/start calls so far; the scene at start-up is episode 0
        self.frames = 0             # frames published so far: the simulated clock
        self.laser_requested = False
        self.laser_requested_at = -math.inf    # in frames, like the two below
        self.last_command = -math.inf          # the frame a valid command answered
        self.laser_lit = False                 # the laser in the last frame
        self.watchdog_trips = 0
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
        par = {n: self.get_parameter(n).value for n in
               ('pattern', 'tau', 'seed', 'image_width', 'image_height', 'renderer')}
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
        self.laser_requested = self.laser_lit = False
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
            targets = command_targets(list(msg.name), list(msg.position))
        except ValueError as e:
            self.get_logger().warning(f'ignored /rlp/joint_command, laser off: {e}',
                                      throttle_duration_sec=2.0)
            self.laser_requested = False
            self.last_command = -math.inf
            return
        self.targets = np.array(K.clip_to_limits(*targets))
        self.last_command = self.frames

    def _on_laser(self, msg):
        self.laser_requested = bool(msg.data)
        self.laser_requested_at = self.frames

    def laser_on(self):
        """The safety rule for the next frame (as the board's watchdog, laser_gate.py)."""
        now = self.frames + 1
        armed = now - self.last_command < WATCHDOG_FRAMES
        if self.laser_requested and not armed:
            if self.laser_lit:
                self.laser_requested = False
                self.watchdog_trips += 1
                self.get_logger().warning(
                    f'no valid /rlp/joint_command for {WATCHDOG_FRAMES * FRAME_S * 1000:.0f} ms '
                    'of simulated time: laser off', throttle_duration_sec=2.0)
            elif now - self.laser_requested_at >= WATCHDOG_FRAMES:
                self.laser_requested = False
        self.laser_lit = self.laser_requested and armed
        return self.laser_lit

    # ---- frames -------------------------------------------------------------------------
    def _tick(self):
        self.frame = self.world.step(self.targets, self.laser_on())
        self.frames += 1
        stamp = self.get_clock().now().to_msg()
        img = self.frame.image
        msg = Image()
        msg.header.stamp = stamp
        msg.header.frame_id = 'camera'
        msg.height, msg.width = img.shape[:2]
        msg.encoding = 'rgb8'
        msg.is_bigendian = 0
        msg.step = msg.width * 3
        msg.data = array.array('B', img.tobytes())     # what rclpy stores: no per-element check
        self.image_pub.publish(msg)
        js = JointState()
        js.header.stamp = stamp
        js.name = list(K.JOINT_NAMES)
        js.position = [float(v) for v in self.frame.joints]
        js.velocity = [float(v) for v in self.frame.velocities]
        self.joint_pub.publish(js)

    def destroy_node(self):
        if self.world is not None:
            self.world.close()
            self.world = None
        super().destroy_node()


def command_targets(names, positions):
    """(pan, tilt) of a /rlp/joint_command, as the driver reads one; ValueError says why not."""
    if names:
        if len(names) != len(positions) or len(set(names)) != len(names):
            raise ValueError(f'{len(names)} names (distinct?) but {len(positions)} positions')
        if set(names) != set(K.JOINT_NAMES):
            raise ValueError(f'joint names must be {list(K.JOINT_NAMES)}, got {names}')
        positions = [positions[names.index(n)] for n in K.JOINT_NAMES]
    elif len(positions) != len(K.JOINT_NAMES):
        raise ValueError(f'{len(positions)} positions without names, expected {len(K.JOINT_NAMES)}')
    if not all(math.isfinite(v) for v in positions):
        raise ValueError(f'non-finite position in {positions}')
    return positions


def main(args=None):
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = SimNode()
        except ValueError as e:       # a bad parameter: one clear line, not a traceback
            print(f'sim_node: error: {e}', file=sys.stderr)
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
