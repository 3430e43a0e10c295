"""The demo's record on its own: the rosbag2 writer (read back with rosbags' Reader, as
ros2 bag and Foxglove would read it) and the episode animation."""
import pathlib
import sys

import numpy as np
import pytest
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Header

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'rlp_policy_pkg'))

from rclpy_helpers import spin_until  # noqa: E402
from rlp_description.qos import EPISODE_QOS  # noqa: E402
from rlp_policy_pkg import animation  # noqa: E402
from rlp_policy_pkg import bag_record  # noqa: E402


def image(stamp_s, value=0):
    msg = Image(height=96, width=96, encoding='rgb8', step=96 * 3)
    msg.header.stamp.sec = stamp_s
    msg.header.frame_id = 'camera'
    msg.data = bytes([value]) * (96 * 96 * 3)
    return msg


def read_bag(path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        conns = {c.topic: c for c in reader.connections}
        messages = [(c.topic, t, raw) for c, t, raw in reader.messages()]
        return reader.message_count, conns, messages, store


def test_the_bag_holds_what_the_node_received(executor, context, tmp_path):
    path = tmp_path / 'demo.bag'
    recorder_node = Node('recorder', context=context)
    talker = Node('talker', context=context)
    executor.add_node(recorder_node)
    executor.add_node(talker)
    recorder = bag_record.BagRecorder(path).subscribe(recorder_node)
    topics = bag_record.TOPICS
    # the episode topic is transient local: published before the recorder matched, it comes
    episode = Header(frame_id='7')
    episode.stamp.sec = 3
    talker.create_publisher(Header, '/rlp/episode', EPISODE_QOS).publish(episode)
    cam = talker.create_publisher(Image, '/camera/image_raw', topics['/camera/image_raw'][1])
    joints = talker.create_publisher(JointState, '/joint_states', 10)
    laser = talker.create_publisher(Bool, '/rlp/laser', 10)
    spin_until(executor, lambda: recorder_node.count_publishers('/camera/image_raw') == 1
               and talker.get_subscriptions_info_by_topic('/rlp/laser'))
    sent = JointState(name=['pan_joint', 'tilt_joint'], position=[0.1, -0.2],
                      velocity=[0.0, 0.0])
    for k in range(5):
        cam.publish(image(k, value=k))
        joints.publish(sent)
    laser.publish(Bool(data=True))
    spin_until(executor, lambda: recorder.counts['/camera/image_raw'] == 5
               and recorder.counts['/joint_states'] == 5 and recorder.counts['/rlp/laser'] == 1
               and recorder.counts['/rlp/episode'] == 1)
    recorder.close(recorder_node)

    count, conns, messages, store = read_bag(path)
    assert set(conns) == set(topics)                      # every topic, even those unheard
    assert {t: conns[t].msgtype for t in conns} == {t: v[0] for t, v in topics.items()}
    assert count == 12
    counts = {t: sum(m[0] == t for m in messages) for t in topics}
    assert counts['/camera/image_raw'] == 5 and counts['/prr/image'] == 0
    assert (path / 'metadata.yaml').read_text().count('storage_identifier: mcap') == 1
    assert list(path.glob('*.mcap'))

    images = [(t, raw) for topic, t, raw in messages if topic == '/camera/image_raw']
    assert [t for t, _ in images] == sorted(t for t, _ in images)   # receive times, in order
    decoded = store.deserialize_cdr(images[2][1], 'sensor_msgs/msg/Image')
    assert (decoded.width, decoded.height, decoded.encoding) == (96, 96, 'rgb8')
    assert decoded.header.stamp.sec == 2 and set(decoded.data) == {2}
    # CDR as ROS 2 writes it (little-endian encapsulation), which rclpy reads back (the
    # padding bytes may differ: Fast CDR leaves them as they were)
    assert bytes(images[2][1][:4]) == serialize_message(image(2, value=2))[:4] == b'\0\1\0\0'
    assert deserialize_message(bytes(images[2][1]), Image) == image(2, value=2)
    raw = next(raw for topic, _, raw in messages if topic == '/joint_states')
    assert store.deserialize_cdr(raw, 'sensor_msgs/msg/JointState').name == sent.name
    raw = next(raw for topic, _, raw in messages if topic == '/rlp/episode')
    assert store.deserialize_cdr(raw, 'std_msgs/msg/Header').frame_id == '7'
    # ros2 bag play offers the publishers' QoS: the episode stays transient local
    qos = conns['/rlp/episode'].ext.offered_qos_profiles[0]
    assert qos.durability.name == 'TRANSIENT_LOCAL' and qos.depth == 1
    assert conns['/camera/image_raw'].ext.offered_qos_profiles[0].reliability.name == \
        'BEST_EFFORT'


def test_a_new_bag_replaces_the_last_one(tmp_path):
    path = tmp_path / 'demo.bag'
    first = bag_record.BagRecorder(path)
    first.write('/rlp/laser', Bool(data=True), receive_ns=1)
    first.close()
    second = bag_record.BagRecorder(path)
    second.write('/rlp/laser', Bool(data=False), receive_ns=2)
    second.write('/rlp/laser', Bool(data=False), receive_ns=3)
    second.close()
    _, _, messages, store = read_bag(path)
    assert [t for _, t, _ in messages] == [2, 3]
    assert store.deserialize_cdr(messages[0][2], 'std_msgs/msg/Bool').data is False


def episode_frames(n=20):
    """A dot walking right along row 40 of a grey camera image; I_reduce losing a column."""
    camera, reduced, pixels = [], [], {}
    for k in range(n):
        stamp = 1_000_000_000 + 50_000_000 * k
        cam = np.full((96, 96, 3), 128, np.uint8)
        prr = np.full((96, 96, 3), 255, np.uint8)
        prr[:, k:] = 0
        camera.append((stamp, cam))
        reduced.append((stamp, prr))
        pixels[stamp] = (10.0 + 3 * k, 40.0, 4.0) if k != 5 else (np.nan, np.nan, 0.0)
    return camera, reduced, pixels


def test_animation_frames_show_the_path_growing_beside_i_reduce():
    camera, reduced, pixels = episode_frames()
    frames = animation.frames(camera, reduced, pixels, every=2, scale=3)
    assert len(frames) == 10
    assert all(f.shape == (288, 288 * 2 + animation.GAP_PX, 3) for f in frames)
    path_px = [np.all(f[:, :288] == animation.PATH_RGB, axis=-1).sum() for f in frames]
    assert path_px[0] == 0 and all(b > a for a, b in zip(path_px[1:], path_px[2:]))
    rows = np.nonzero(np.all(frames[-1][:, :288] == animation.PATH_RGB, axis=-1))[0]
    assert abs(rows.mean() - (40.5 * 3 - 0.5)) < 2             # upscaled pixel centres
    right = frames[-1][:, 288 + animation.GAP_PX:]
    assert np.array_equal(right[::3, ::3], reduced[18][1])     # nearest neighbour, 3x


def test_write_gif_loops_every_second_frame(tmp_path):
    import imageio.v3 as iio
    camera, reduced, pixels = episode_frames()
    path = animation.write_gif(tmp_path / 'ep01_circle.gif', camera, reduced, pixels)
    gif = iio.imread(path, index=None)
    assert gif.shape[:3] == (10, 288, 288 * 2 + animation.GAP_PX)
    meta = iio.immeta(path, index=0)
    assert meta['duration'] == 100 and meta['loop'] == 0
    with pytest.raises(ValueError):
        animation.write_gif(tmp_path / 'none.gif', camera, [], pixels)
