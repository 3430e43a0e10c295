"""The graph's topics as a rosbag2 in MCAP, for `ros2 bag info|play` and Foxglove.

    recorder = BagRecorder('out/demo.bag')
    recorder.subscribe(node)          # every topic of TOPICS, as `ros2 bag record` would
    ...                               # spin the node
    recorder.close()                  # writes metadata.yaml

ros2 bag is not on PyPI, so rosbags (pure Python) writes the bag: metadata.yaml (version 9,
Jazzy's) and one .mcap file with zstd-compressed chunks. Each message is stored as the CDR
bytes the subscription received (raw=True: nothing is deserialized or re-encoded), stamped
with its receive time, and each topic with its publishers' QoS so that `ros2 bag play`
offers the same (the episode topic stays transient local).
"""
import importlib
import os
import shutil
import time
from collections import Counter

from rclpy.qos import HistoryPolicy, QoSProfile
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_typestore

from rlp_description import topics as T
from rlp_description.qos import DEFAULT_DEPTH, EPISODE_QOS, SENSOR_QOS

RELIABLE = QoSProfile(depth=DEFAULT_DEPTH)
QUEUE_DEPTH = 1000              # per topic: 50 s of one topic at 20 Hz
# topic -> (type, the publisher's QoS: README's topic table)
TOPICS = {
    T.CAMERA_IMAGE: ('sensor_msgs/msg/Image', SENSOR_QOS),
    T.PRR_IMAGE: ('sensor_msgs/msg/Image', RELIABLE),
    T.PRR_LASER_PIXEL: ('geometry_msgs/msg/PointStamped', RELIABLE),
    T.PRR_REMAINING: ('std_msgs/msg/Float32', RELIABLE),
    T.JOINT_STATES: ('sensor_msgs/msg/JointState', RELIABLE),
    T.JOINT_COMMAND: ('sensor_msgs/msg/JointState', RELIABLE),
    T.LASER: ('std_msgs/msg/Bool', RELIABLE),
    T.EPISODE: ('std_msgs/msg/Header', EPISODE_QOS),
}


def message_class(msgtype):
    """'sensor_msgs/msg/Image' -> sensor_msgs.msg.Image."""
    package, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def bag_qos(profile):
    """An rclpy QoSProfile as rosbags' Qos (what metadata.yaml and the MCAP channel carry)."""
    never = QosTime(0, 0)             # rosbag2 writes 0 for the default, infinite durations
    return Qos(QosHistory(int(profile.history)), profile.depth,
               QosReliability(int(profile.reliability)),
               QosDurability(int(profile.durability)), never, never,
               QosLiveliness(int(profile.liveliness)), never, False)


class BagRecorder:
    """Writes what a node receives on `topics` into a new bag at `path` (replaced if a bag)."""

    def __init__(self, path, topics=None):
        self.path, self.topics = os.fspath(path), dict(TOPICS if topics is None else topics)
        if os.path.isfile(os.path.join(self.path, 'metadata.yaml')):
            shutil.rmtree(self.path)          # the previous run's bag, as other outputs are
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.writer.open()
        store = get_typestore(Stores.ROS2_JAZZY)
        self.connections = {
            topic: self.writer.add_connection(topic, msgtype, typestore=store,
                                              offered_qos_profiles=[bag_qos(qos)])
            for topic, (msgtype, qos) in self.topics.items()}
        self.counts = Counter()
        self.bytes = 0
        self._subscriptions = []

    def write(self, topic, data, receive_ns=None):
        """One message: its CDR bytes (or a message, serialized here) at its receive time."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            from rclpy.serialization import serialize_message
            data = serialize_message(data)
        if self.writer is None:
            return                            # closed: late callbacks are dropped
        self.writer.write(self.connections[topic], time.time_ns() if receive_ns is None
                          else receive_ns, data)
        self.counts[topic] += 1
        self.bytes += len(data)

    def subscribe(self, node):
        """Raw subscriptions on `node` for every topic, with the publishers' QoS."""
        for topic, (msgtype, qos) in self.topics.items():
            # a deep queue: nothing is lost while the node is busy writing a figure
            deep = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(qos.depth, QUEUE_DEPTH),
                              reliability=qos.reliability, durability=qos.durability)
            self._subscriptions.append(node.create_subscription(
                message_class(msgtype), topic, lambda data, t=topic: self.write(t, data), deep,
                raw=True))
        return self

    def close(self, node=None):
        """Stop recording (the subscriptions go, when `node` is given) and finish the bag."""
        if node is not None:
            for sub in self._subscriptions:
                node.destroy_subscription(sub)
        self._subscriptions = []
        if self.writer is not None:
            self.writer.close()
            self.writer = None
        return self.path
