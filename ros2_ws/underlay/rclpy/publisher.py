"""rclpy.publisher.Publisher: writes one message type to one topic."""
import time

from rlp_underlay import dds


class Publisher:

    def __init__(self, node, msg_type, topic, qos_profile, callback_group=None):
        from cyclonedds.pub import DataWriter
        self._node = node
        self.msg_type = msg_type
        self.topic = topic
        self.qos_profile = qos_profile
        self.event_handlers = []
        dds_topic = node._dds_topic('rt' + topic, msg_type._dds_type)
        qos = dds.endpoint_qos(qos_profile, dds.topic_user_data(msg_type._TYPE_HASH))
        self._writer = DataWriter(node.context._participant, dds_topic, qos)
        self._gid = dds.guid_bytes(self._writer)
        self._serializer = dds.Serializer(msg_type._dds_type)

    @property
    def topic_name(self):
        return self.topic

    @property
    def handle(self):
        return self._writer

    def publish(self, msg):
        """Publish a message of this publisher's type (or its serialized bytes)."""
        if isinstance(msg, (bytes, bytearray, memoryview)):
            from rclpy.serialization import deserialize_message
            msg = deserialize_message(bytes(msg), self.msg_type)
        elif not isinstance(msg, self.msg_type):
            raise TypeError(f"Expected {self.msg_type.__module__}.{self.msg_type.__name__}, "
                            f"got {type(msg).__module__}.{type(msg).__name__}")
        if not self._node.context.ok():
            from rclpy._rclpy_pybind11 import RCLError
            raise RCLError('publisher is invalid: the context was shut down')
        self._serializer.write(self._writer, msg._to_dds())

    def get_subscription_count(self):
        return len(self._writer.get_matched_subscriptions())

    def assert_liveliness(self):
        pass

    def wait_for_all_acked(self, timeout=None):
        from rclpy.duration import Duration
        deadline = None
        if timeout is not None:
            seconds = timeout.nanoseconds / 1e9 if isinstance(timeout, Duration) else timeout
            deadline = time.monotonic() + max(seconds, 0)
        try:
            self._writer.wait_for_acks(
                dds.duration(seconds=max(deadline - time.monotonic(), 0))
                if deadline is not None else dds.duration(infinite=True))
            return True
        except Exception:
            return False

    def destroy(self):
        self._node.destroy_publisher(self)

    def _destroy(self):
        self._node._graph_dissociate(self._gid, True)
        dds.delete_entity(self._writer)
        self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()
