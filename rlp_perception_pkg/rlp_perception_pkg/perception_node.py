"""perception_node: camera frames in; the PRR image, laser pixel, SPR reward and
remaining ratio out (docs/design.md sections 2 and 5).

    /camera/image_raw  sensor_msgs/Image, rgb8 | bgr8 | rgba8, any size (sensor-data QoS)
                       -> resized to image_width x image_height (96 x 96) -> PRR step
    /prr/image         sensor_msgs/Image rgb8: I_reduce
    /prr/laser_pixel   geometry_msgs/PointStamped: x, y the laser centroid in pixels of
                       /prr/image, z its area in pixels; x, y NaN (z 0) when not seen
    /prr/reward        std_msgs/Float32: the SPR reward of the step
    /prr/remaining     std_msgs/Float32: remaining / initial pattern pixels (eq 25)
    /rlp/episode       std_msgs/Header in (reliable, transient local), from sim_node or
                       driver_node on /rlp/start: a new frame_id starts an episode, whose
                       initial pattern is the first camera frame stamped at or after the
                       episode's stamp; older frames show the old scene and are dropped
                       silently. The very first frame the node gets, with no episode yet,
                       starts one too (so a camera alone works).

Image and PointStamped carry the camera frame's header. The first frame of an episode
gives /prr/image, /prr/laser_pixel and /prr/remaining (1.0, or 0.0 if it shows no
pattern) but no reward: a reward needs a step. A frame that cannot be used is dropped
with a rate-limited warning (at most one every log_period_s) naming the problem; the next
good frame is processed as usual.
"""
import dataclasses
import sys

from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Float32, Header

from rlp_description import image_msgs
from rlp_description import topics as T
from rlp_description.episodes import EpisodeFollower, FutureEpisode
from rlp_description.node_main import run
from rlp_description.qos import DEFAULT_DEPTH, EPISODE_QOS, SENSOR_QOS

from .metrics import remaining_ratio
from .prr import PRR, PRRParams
from .reward import SPRReward


class PerceptionNode(Node):

    def __init__(self, **kwargs):
        super().__init__('perception_node', **kwargs)
        self.width = self.declare_parameter('image_width', image_msgs.IMAGE_SIZE).value
        self.height = self.declare_parameter('image_height', image_msgs.IMAGE_SIZE).value
        self.log_period_s = self.declare_parameter('log_period_s', 2.0).value
        # Every PRR threshold is a parameter prr.<name>, e.g. prr.plane_gray_min.
        params = PRRParams(**{f.name: self.declare_parameter(f'prr.{f.name}', f.default).value
                              for f in dataclasses.fields(PRRParams)})
        if self.width < 1 or self.height < 1:
            raise ValueError(f'image_width and image_height must be positive, got '
                             f'{self.width} x {self.height}')

        self.prr = PRR(self.height, self.width, params)
        self.reward = SPRReward()
        self.episode_pending = True         # the first frame starts the first episode
        self.episodes = 0
        self.episode = EpisodeFollower()
        self.dropped = {}                   # reason -> count

        # Outputs are reliable: they reach reliable and best-effort subscribers alike.
        self.image_pub = self.create_publisher(Image, T.PRR_IMAGE, DEFAULT_DEPTH)
        self.pixel_pub = self.create_publisher(PointStamped, T.PRR_LASER_PIXEL, DEFAULT_DEPTH)
        self.reward_pub = self.create_publisher(Float32, T.PRR_REWARD, DEFAULT_DEPTH)
        self.remaining_pub = self.create_publisher(Float32, T.PRR_REMAINING, DEFAULT_DEPTH)
        self.create_subscription(Image, T.CAMERA_IMAGE, self.on_image, SENSOR_QOS)
        self.create_subscription(Header, T.EPISODE, self.on_episode, EPISODE_QOS)

    def on_episode(self, msg):
        try:
            if self.episode.update(msg, self.get_clock().now().nanoseconds):
                self.episode_pending = True
        except FutureEpisode as e:
            self.get_logger().warning(str(e), throttle_duration_sec=2.0)

    def on_image(self, msg):
        if self.episode.is_stale(msg.header.stamp):
            return                          # taken before the episode: the old scene
        try:
            frame = image_msgs.resize(image_msgs.decode(msg), self.width, self.height)
        except image_msgs.BadImage as bad:
            self.dropped[bad.reason] = self.dropped.get(bad.reason, 0) + 1
            self.get_logger().warning(f'dropped a /camera/image_raw frame: {bad}',
                                      throttle_duration_sec=self.log_period_s)
            return
        if self.episode_pending:
            self.episode_pending = False
            self.episodes += 1
            image = self.prr.reset(frame)
            self.reward.reset()
            self.publish(msg.header, image, self.prr.centroid,
                         int((self.prr.laser > 0).sum()), None,
                         remaining_ratio(self.prr.remaining_px, self.prr.pattern_px))
            return
        r = self.prr.step(frame)
        step = self.reward.step(r.laser_px, r.overlap_px)
        self.publish(msg.header, r.image, r.centroid, r.laser_px, float(step.reward[0]),
                     remaining_ratio(r.remaining_px, r.pattern_px))

    def publish(self, header, image, centroid, area, reward, remaining):
        self.image_pub.publish(image_msgs.encode(image, header))
        point = PointStamped()
        point.header = header
        point.point.x, point.point.y = float(centroid[0]), float(centroid[1])
        point.point.z = float(area)
        self.pixel_pub.publish(point)
        if reward is not None:
            self.reward_pub.publish(Float32(data=reward))
        self.remaining_pub.publish(Float32(data=float(remaining)))


def main(args=None):
    return run(PerceptionNode, args, error_prefix='perception_node: ')


if __name__ == '__main__':
    sys.exit(main())
