"""rclpy.subscription.Subscription: delivers one topic's messages to a callback."""
import inspect

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
from cyclonedds.internal import InvalidSample

from rlp_underlay import dds


class Subscription:

    def __init__(self, node, msg_type, topic, callback, callback_group, qos_profile, raw=False):
        from cyclonedds.sub import DataReader
        self._node = node
        self.msg_type = msg_type
        self.topic = topic
        self.callback = callback
        self.callback_group = callback_group
        self.qos_profile = qos_profile
        self.raw = raw
        self.event_handlers = []
        self._pass_info = _takes_two_arguments(callback)
        dds_topic = node._dds_topic('rt' + topic, msg_type._dds_type)
        qos = dds.endpoint_qos(qos_profile, dds.topic_user_data(msg_type._TYPE_HASH),
                               reader=True)
        self._reader = DataReader(node.context._participant, dds_topic, qos)
        self._condition = ReadCondition(
            self._reader, SampleState.Any | ViewState.Any | InstanceState.Any)
        self._gid = dds.guid_bytes(self._reader)

    @property
    def topic_name(self):
        return self.topic

    @property
    def handle(self):
        return self._reader

    def get_publisher_count(self):
        return len(self._reader.get_matched_publications())

    def _take(self):
        """The next message (and its info), or None: invalid samples are dropped."""
        while True:
            samples = self._reader.take(N=1)
            if not samples:
                return None
            sample = samples[0]
            if isinstance(sample, InvalidSample):
                continue
            info = sample.sample_info
            if self.raw:
                msg = sample.serialize(use_version_2=False)
            else:
                msg = self.msg_type._from_dds(sample)
            return msg, {'source_timestamp': info.source_timestamp,
                         'received_timestamp': getattr(info, 'reception_timestamp', 0),
                         'publication_sequence_number': 0, 'reception_sequence_number': 0}

    def _execute(self, taken):
        msg, info = taken
        if self._pass_info:
            return self.callback(msg, info)
        return self.callback(msg)

    def destroy(self):
        self._node.destroy_subscription(self)

    def _destroy(self):
        self._node._graph_dissociate(self._gid, False)
        dds.delete_entity(self._condition)
        dds.delete_entity(self._reader)
        self._reader = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()


def _takes_two_arguments(callback):
    try:
        params = [p for p in inspect.signature(callback).parameters.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    except (TypeError, ValueError):
        return False
    return len(params) == 2
