"""The ROS graph as rmw_cyclonedds sees it: DDS discovery plus `ros_discovery_info`.

Topics, types and endpoint counts come from Cyclone's built-in discovery topics; which node
owns which endpoint comes from the ParticipantEntitiesInfo messages that every ROS 2 process
publishes on `ros_discovery_info` (TRANSIENT_LOCAL). This process publishes its own, so a
Jazzy `ros2 node list` lists underlay nodes.
"""
import contextlib
import threading

from cyclonedds.builtin import (BuiltinDataReader, BuiltinTopicDcpsParticipant,
                                BuiltinTopicDcpsPublication, BuiltinTopicDcpsSubscription)
from cyclonedds.core import InstanceState
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from rlp_underlay import dds

DISCOVERY_TOPIC = 'ros_discovery_info'


class Endpoint:
    __slots__ = ('gid', 'participant_gid', 'topic_name', 'type_name', 'qos', 'kind')

    def __init__(self, sample, kind):
        self.gid = sample.key.bytes
        self.participant_gid = sample.participant_key.bytes
        self.topic_name = sample.topic_name
        self.type_name = sample.type_name
        self.qos = sample.qos
        self.kind = kind


class Graph:
    """One per context: a cache of the DDS graph, refreshed whenever it is queried."""

    def __init__(self, participant):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rmw_dds_common.msg import Gid, NodeEntitiesInfo, ParticipantEntitiesInfo
        self._Gid, self._NodeInfo, self._Info = Gid, NodeEntitiesInfo, ParticipantEntitiesInfo
        self._lock = threading.RLock()
        self.participant_gid = dds.guid_bytes(participant)
        self._participants = BuiltinDataReader(participant, BuiltinTopicDcpsParticipant)
        self._publications = BuiltinDataReader(participant, BuiltinTopicDcpsPublication)
        self._subscriptions = BuiltinDataReader(participant, BuiltinTopicDcpsSubscription)
        profile = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        user_data = dds.topic_user_data(ParticipantEntitiesInfo._TYPE_HASH)
        dds.ensure_type_info(ParticipantEntitiesInfo._dds_type)
        topic = Topic(participant, DISCOVERY_TOPIC, ParticipantEntitiesInfo._dds_type)
        self._info_writer = DataWriter(participant, topic, dds.endpoint_qos(profile, user_data))
        # The topic is keyless: every participant's samples share one instance, so a
        # KEEP_LAST 1 reader would keep only the latest participant's. Keep them all.
        everything = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._info_reader = DataReader(participant, topic,
                                       dds.endpoint_qos(everything, user_data, reader=True))
        self._alive_participants = set()
        self._endpoints = {}          # gid -> Endpoint
        self._remote_nodes = {}       # participant gid -> [(namespace, name, readers, writers)]
        self._local_nodes = {}        # key -> [namespace, name, set(readers), set(writers)]
        self._gid_cache = {}
        self._batch_depth = 0
        self._dirty = False

    # -- this process's nodes -------------------------------------------------------------

    def add_node(self, key, namespace, name):
        with self._lock:
            self._local_nodes[key] = [namespace, name, set(), set()]
            self._publish()

    def remove_node(self, key):
        with self._lock:
            if self._local_nodes.pop(key, None) is not None:
                self._publish()

    def associate(self, key, gid, is_writer):
        with self._lock:
            self._local_nodes[key][3 if is_writer else 2].add(gid)
            self._publish()

    def dissociate(self, key, gid, is_writer):
        with self._lock:
            node = self._local_nodes.get(key)
            if node is not None:
                node[3 if is_writer else 2].discard(gid)
                self._publish()

    @contextlib.contextmanager
    def batch(self):
        """Publish one ParticipantEntitiesInfo for many changes (a node's services, say)."""
        with self._lock:
            self._batch_depth += 1
            try:
                yield
            finally:
                self._batch_depth -= 1
                if self._batch_depth == 0 and self._dirty:
                    self._publish()

    def _publish(self):
        if self._batch_depth:
            self._dirty = True
            return
        self._dirty = False
        info = self._Info(
            gid=self._gid_msg(self.participant_gid),
            node_entities_info_seq=[
                self._NodeInfo(node_namespace=ns, node_name=name,
                               reader_gid_seq=[self._gid_msg(g) for g in sorted(readers)],
                               writer_gid_seq=[self._gid_msg(g) for g in sorted(writers)])
                for ns, name, readers, writers in self._local_nodes.values()])
        self._info_writer.write(info._to_dds())

    def _gid_msg(self, gid):
        msg = self._gid_cache.get(gid)
        if msg is None:
            msg = self._gid_cache[gid] = self._Gid(data=list(gid))
        return msg

    # -- the whole graph ---------------------------------------------------------------------

    def refresh(self):
        with self._lock:
            for sample in self._take(self._participants):
                gid = _key_bytes(sample)
                if _alive(sample):
                    self._alive_participants.add(gid)
                else:
                    self._alive_participants.discard(gid)
                    self._remote_nodes.pop(gid, None)
            for reader, kind in ((self._publications, 'writer'), (self._subscriptions, 'reader')):
                for sample in self._take(reader):
                    if _alive(sample) and not isinstance(sample, InvalidSample):
                        self._endpoints[sample.key.bytes] = Endpoint(sample, kind)
                    else:
                        self._endpoints.pop(_key_bytes(sample), None)
            for sample in self._take(self._info_reader):
                if isinstance(sample, InvalidSample):
                    continue
                info = self._Info._from_dds(sample)
                pgid = bytes(info.gid.data)
                self._remote_nodes[pgid] = [
                    (n.node_namespace, n.node_name,
                     {bytes(g.data) for g in n.reader_gid_seq},
                     {bytes(g.data) for g in n.writer_gid_seq})
                    for n in info.node_entities_info_seq]

    @staticmethod
    def _take(reader):
        samples = []
        while True:
            batch = reader.take(N=256)
            samples += batch
            if len(batch) < 256:
                return samples

    def nodes(self):
        """(namespace, name, reader gids, writer gids) of every node in the graph."""
        self.refresh()
        with self._lock:
            out = []
            for pgid, nodes in self._remote_nodes.items():
                if pgid == self.participant_gid:
                    continue
                if pgid in self._alive_participants:
                    out += nodes
            out += [tuple(n) for n in self._local_nodes.values()]
            return out

    def endpoints(self, kind=None, topic_name=None):
        self.refresh()
        with self._lock:
            return [e for e in self._endpoints.values()
                    if (kind is None or e.kind == kind)
                    and (topic_name is None or e.topic_name == topic_name)
                    and e.participant_gid in self._alive_participants]

    def node_of(self, gid):
        for namespace, name, readers, writers in self.nodes():
            if gid in readers or gid in writers:
                return namespace, name
        return None

    def close(self):
        for entity in (self._info_writer, self._info_reader, self._participants,
                       self._publications, self._subscriptions):
            dds.delete_entity(entity)


def _alive(sample):
    return sample.sample_info.instance_state == InstanceState.Alive


def _key_bytes(sample):
    if isinstance(sample, InvalidSample):
        return sample.sample.key.bytes
    return sample.key.bytes
