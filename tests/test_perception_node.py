"""perception_node in-process with rclpy: frames in, the four outputs checked against the
library, the episode start (/rlp/episode, stale frames dropped), every bad-input case and
the rate-limited log.

Each test has its own rclpy Context and executor (tests/rclpy_helpers.py). Frames go one
at a time: the test waits (with a deadline) for the outputs carrying a frame's stamp
before it sends the next, so a bad frame followed by a good one proves the bad one was
dropped once the good one's outputs arrive.
"""
import math
import pathlib
import sys

import cv2
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image
from std_msgs.msg import Float32, Header

from rclpy_helpers import spin_until

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_perception_pkg'))

from rlp_description import image_msgs  # noqa: E402
from rlp_description.qos import EPISODE_QOS  # noqa: E402
from rlp_perception_pkg import synthetic  # noqa: E402
from rlp_perception_pkg.metrics import remaining_ratio  # noqa: E402
from rlp_perception_pkg.perception_node import PerceptionNode  # noqa: E402
from rlp_perception_pkg.prr import PRR  # noqa: E402
from rlp_perception_pkg.reward import SPRReward  # noqa: E402

START = (-0.15, 0.15)


class Rig:
    """The node under test plus a peer node that feeds it and listens to it."""

    def __init__(self, context, executor, **params):
        overrides = [Parameter(k, value=v) for k, v in {'log_period_s': 3600.0, **params}.items()]
        self.node = PerceptionNode(context=context, parameter_overrides=overrides)
        self.peer = Node('perception_test_peer', context=context)
        self.executor = executor
        executor.add_node(self.node)
        executor.add_node(self.peer)
        self.camera = self.peer.create_publisher(Image, '/camera/image_raw', 10)
        self.got = {name: {} for name in ('image', 'pixel', 'reward', 'remaining')}
        self._last_stamp = None
        sub = self.peer.create_subscription
        sub(Image, '/prr/image', lambda m: self._keep('image', m, m.header), 10)
        sub(PointStamped, '/prr/laser_pixel', lambda m: self._keep('pixel', m, m.header), 10)
        # Float32 has no header: it belongs to the frame whose image came last.
        sub(Float32, '/prr/reward', lambda m: self._keep('reward', m, None), 10)
        sub(Float32, '/prr/remaining', lambda m: self._keep('remaining', m, None), 10)
        self.episode = self.peer.create_publisher(Header, '/rlp/episode', EPISODE_QOS)
        self.episode_count = 0
        spin_until(executor, lambda: self.peer.count_subscribers('/camera/image_raw') >= 1
                   and self.peer.count_publishers('/prr/remaining') >= 1
                   and self.peer.count_subscribers('/rlp/episode') >= 1)
        self.stamp = 0

    def _keep(self, name, msg, header):
        key = _key(header.stamp) if header is not None else self._last_stamp
        if name == 'image':
            self._last_stamp = key
        self.got[name][key] = msg

    def send(self, image_msg, wait=True, stamp=None):
        """Publish a frame with a fresh stamp (or `stamp`, in seconds); wait for its image,
        pixel and remaining."""
        self.stamp = self.stamp + 1 if stamp is None else stamp
        image_msg.header = Header(stamp=Time(sec=self.stamp, nanosec=7), frame_id='camera')
        self.camera.publish(image_msg)
        key = (self.stamp, 7)
        if wait:
            spin_until(self.executor, lambda: key in self.got['image']
                       and key in self.got['pixel'] and key in self.got['remaining'])
        return key

    def start_episode(self, stamp=None):
        """Announce a new episode as sim_node does on /rlp/start, stamped at `stamp`
        seconds (default: the next frame's); wait until the node has it."""
        self.episode_count += 1
        sec = self.stamp + 1 if stamp is None else stamp
        self.episode.publish(Header(stamp=Time(sec=sec, nanosec=7),
                                    frame_id=str(self.episode_count)))
        spin_until(self.executor, lambda: self.node.episode.episode_id == str(self.episode_count))


def _key(stamp):
    return (stamp.sec, stamp.nanosec)


def rgb8(frame):
    return image_msgs.encode(frame, Header())


def raw(frame, encoding, pad=0):
    """An Image of frame in another encoding, with `pad` spare bytes at each row's end."""
    pixels = {'rgb8': frame, 'bgr8': frame[..., ::-1],
              'rgba8': np.dstack([frame, np.full(frame.shape[:2], 200, np.uint8)])}[encoding]
    h, w, c = pixels.shape
    rows = np.zeros((h, w * c + pad), np.uint8)
    rows[:, :w * c] = pixels.reshape(h, -1)
    return Image(height=h, width=w, encoding=encoding, is_bigendian=0, step=w * c + pad,
                 data=rows.tobytes())


@pytest.fixture
def scene():
    return synthetic.random_scene(5, tau=1.0)


def test_outputs_follow_the_library_frame_by_frame(context, executor, scene):
    rig = Rig(context, executor)
    hits = [(0.12 * np.cos(a), 0.12 * np.sin(a)) for a in np.linspace(0, 1.5, 6)]
    frames = [scene.render(dot_uv=START)] + [scene.render(dot_uv=h) for h in hits]
    frames.append(scene.render())                       # the dot leaves the board
    prr, reward = PRR(), SPRReward()

    key = rig.send(rgb8(frames[0]))
    assert np.array_equal(image_msgs.decode(rig.got['image'][key]), prr.reset(frames[0]))
    reward.reset()
    assert key not in rig.got['reward']
    assert rig.got['remaining'][key].data == 1.0

    for frame in frames[1:]:
        key = rig.send(rgb8(frame))
        spin_until(executor, lambda: key in rig.got['reward'])
        want = prr.step(frame)
        step = reward.step(want.laser_px, want.overlap_px)
        image, pixel = rig.got['image'][key], rig.got['pixel'][key]
        assert image.header.frame_id == pixel.header.frame_id == 'camera'
        assert (image.encoding, image.width, image.height) == ('rgb8', 96, 96)
        assert np.array_equal(image_msgs.decode(image), want.image)
        if want.laser_px:
            assert (pixel.point.x, pixel.point.y) == pytest.approx(want.centroid, abs=1e-9)
        else:
            assert math.isnan(pixel.point.x) and math.isnan(pixel.point.y)
        assert pixel.point.z == want.laser_px
        assert rig.got['reward'][key].data == pytest.approx(step.reward[0], abs=1e-6)
        assert rig.got['remaining'][key].data == pytest.approx(
            remaining_ratio(want.remaining_px, want.pattern_px), abs=1e-6)
    assert want.laser_px == 0 and rig.got['reward'][key].data < -0.5   # off-plane penalty
    assert rig.node.dropped == {}


def test_other_encodings_and_sizes_are_converted(context, executor, scene):
    rig = Rig(context, executor)
    big = cv2.resize(scene.render(dot_uv=START), (192, 160), interpolation=cv2.INTER_NEAREST)
    expected = cv2.resize(big, (96, 96), interpolation=cv2.INTER_AREA)
    for encoding, pad in (('rgb8', 0), ('bgr8', 5), ('rgba8', 3)):
        rig.start_episode()
        key = rig.send(raw(big, encoding, pad))
        assert np.array_equal(image_msgs.decode(rig.got['image'][key]), expected), encoding
    assert rig.node.dropped == {}


def test_episode_start_makes_the_next_frame_the_pattern(context, executor, scene):
    rig = Rig(context, executor)
    rig.send(rgb8(scene.render(dot_uv=START)))
    rig.send(rgb8(scene.render(dot_uv=(0.12, 0.0))))
    other = synthetic.random_scene(9, tau=1.0, pattern='lemniscate')
    rig.start_episode()
    first = other.render(dot_uv=START)
    key = rig.send(rgb8(first))
    assert np.array_equal(image_msgs.decode(rig.got['image'][key]), first)
    assert key not in rig.got['reward'] and rig.got['remaining'][key].data == 1.0
    key = rig.send(rgb8(other.render(dot_uv=(0.0, 0.0))))
    spin_until(executor, lambda: key in rig.got['reward'])
    assert rig.node.episodes == 2


def test_a_frame_stamped_before_the_episode_is_not_its_pattern(context, executor, scene):
    rig = Rig(context, executor)
    rig.send(rgb8(scene.render(dot_uv=START)))                 # episode 1: camera only
    other = synthetic.random_scene(9, tau=1.0, pattern='lemniscate')
    rig.start_episode(stamp=rig.stamp + 2)
    stale = rig.send(rgb8(scene.render(dot_uv=(0.12, 0.0))), wait=False)   # the old scene
    first = other.render(dot_uv=START)
    key = rig.send(rgb8(first), stamp=rig.stamp + 1)           # stamped at the episode
    assert stale not in rig.got['image'] and stale not in rig.got['remaining']
    assert np.array_equal(image_msgs.decode(rig.got['image'][key]), first)
    assert key not in rig.got['reward'] and rig.got['remaining'][key].data == 1.0
    assert rig.node.episodes == 2 and rig.node.dropped == {}
    key = rig.send(rgb8(other.render(dot_uv=(0.0, 0.0))))     # and the episode goes on
    spin_until(executor, lambda: key in rig.got['reward'])


def bad_images(frame):
    good = raw(frame, 'rgb8')
    return {
        'encoding': Image(height=96, width=96, encoding='mono8', step=96,
                          data=bytes(96 * 96)),
        'data': Image(height=96, width=96, encoding='rgb8', step=288,
                      data=bytes(good.data)[:288 * 95]),
        'size': Image(height=0, width=96, encoding='rgb8', step=288, data=b''),
        'step': Image(height=96, width=96, encoding='rgb8', step=200,
                      data=bytes(good.data)),
    }


def dropped_lines(capfd):
    """The node's warnings about dropped frames (rclpy logs them to stderr)."""
    return [line for line in capfd.readouterr().err.splitlines()
            if 'dropped a /camera/image_raw frame' in line]


@pytest.mark.parametrize('reason, words', [('encoding', "unsupported encoding 'mono8'"),
                                           ('data', 'shorter than step x height'),
                                           ('size', 'zero size'),
                                           ('step', 'smaller than width x channels')])
def test_bad_input_is_dropped_and_logged_once(context, executor, scene, capfd, reason, words):
    rig = Rig(context, executor)
    rig.send(rgb8(scene.render(dot_uv=START)))
    bad = [rig.send(bad_images(scene.render())[reason], wait=False) for _ in range(3)]
    key = rig.send(rgb8(scene.render(dot_uv=(0.12, 0.0))))    # processed as usual
    spin_until(executor, lambda: key in rig.got['reward'])
    assert all(k not in rig.got['image'] and k not in rig.got['pixel'] for k in bad)
    assert rig.node.dropped == {reason: 3}
    lines = dropped_lines(capfd)
    assert len(lines) == 1 and words in lines[0]
    assert rig.got['pixel'][key].point.z > 0


def test_log_repeats_after_the_period(context, executor, scene, capfd):
    rig = Rig(context, executor, log_period_s=0.0)
    rig.send(rgb8(scene.render(dot_uv=START)))
    for _ in range(2):
        rig.send(bad_images(scene.render())['size'], wait=False)
    rig.send(rgb8(scene.render(dot_uv=(0.12, 0.0))))
    assert len(dropped_lines(capfd)) == 2


def test_a_bad_prr_parameter_is_refused_at_start_up(context):
    with pytest.raises(ValueError, match='blur_ksize must be an odd positive integer'):
        PerceptionNode(context=context,
                       parameter_overrides=[Parameter('prr.blur_ksize', value=4)])


def test_an_episode_stamped_in_the_future_is_refused_with_a_log_line(context, executor, scene, capfd):
    rig = Rig(context, executor)
    rig.send(rgb8(scene.render(dot_uv=START)))
    rig.episode.publish(Header(stamp=Time(sec=2**31 - 1), frame_id='99'))
    spin_until(executor, lambda: 'stamped' in capfd.readouterr().err)
    assert rig.node.episode.episode_id != '99'
    key = rig.send(rgb8(scene.render(dot_uv=START)))     # frames still flow
    assert key in rig.got['image']
    rig.start_episode()                                  # and a sane episode still starts
