"""The underlay seen from plain Cyclone DDS, the way rmw_cyclonedds_cpp peers see it.

A raw cyclonedds-python participant, with types written here independently from the
underlay's generator, plays the part of a ROS 2 Jazzy process (ROS2_WIRE_FACTS.md).
"""
import os
import time
from dataclasses import dataclass

import pytest
from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct, types
from cyclonedds.idl.annotations import final
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until

STRING_HASH = 'RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18'


@final
@dataclass
class RawString(IdlStruct, typename='std_msgs::msg::dds_::String_'):
    data: str


@final
@dataclass
class RawGid(IdlStruct, typename='rmw_dds_common::msg::dds_::Gid_'):
    data: types.array[types.uint8, 16]


@final
@dataclass
class RawNodeInfo(IdlStruct, typename='rmw_dds_common::msg::dds_::NodeEntitiesInfo_'):
    node_namespace: types.bounded_str[256]
    node_name: types.bounded_str[256]
    reader_gid_seq: types.sequence[RawGid]
    writer_gid_seq: types.sequence[RawGid]


@final
@dataclass
class RawParticipantInfo(IdlStruct,
                         typename='rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_'):
    gid: RawGid
    node_entities_info_seq: types.sequence[RawNodeInfo]


@final
@dataclass
class RawTriggerRequest(IdlStruct, typename='std_srvs::srv::dds_::Trigger_Request_'):
    guid: types.uint64
    seq: types.int64
    structure_needs_at_least_one_member: types.uint8


@final
@dataclass
class RawTriggerResponse(IdlStruct, typename='std_srvs::srv::dds_::Trigger_Response_'):
    guid: types.uint64
    seq: types.int64
    success: bool
    message: str


def ros_qos(durability=Policy.Durability.Volatile, depth=10):
    """rclpy's default QoS as a plain DDS peer must spell it: explicit, XCDR1."""
    return Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), durability,
               Policy.History.KeepLast(depth),
               Policy.DataRepresentation(use_cdrv0_representation=True),
               # rmw_cyclonedds peers send no XTypes info: only type names must agree
               Policy.TypeConsistency.AllowTypeCoercion(ignore_member_names=True))


@pytest.fixture
def raw(context):
    participant = DomainParticipant(int(os.environ['ROS_DOMAIN_ID']))
    yield participant
    participant.__del__()


def wait_for(predicate, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f'condition not reached within {timeout} s')
        time.sleep(0.01)


def take_valid(reader):
    return [s for s in reader.take(N=100) if not isinstance(s, InvalidSample)]


def test_plain_dds_reader_hears_an_rclpy_publisher(context, executor, raw):
    reader = DataReader(raw, Topic(raw, 'rt/chatter', RawString), ros_qos())
    node = Node('talker', context=context)
    pub = node.create_publisher(String, 'chatter', 10)
    wait_for(lambda: pub.get_subscription_count() == 1)
    pub.publish(String(data='hi'))
    got = []
    wait_for(lambda: got.extend(take_valid(reader)) or got)
    assert got[0].data == 'hi'


def test_rclpy_subscription_hears_a_plain_dds_writer(context, executor, raw):
    node = Node('listener', context=context)
    executor.add_node(node)
    got = []
    sub = node.create_subscription(String, 'chatter', lambda m: got.append(m.data), 10)
    writer = DataWriter(raw, Topic(raw, 'rt/chatter', RawString), ros_qos())
    wait_for(lambda: sub.get_publisher_count() == 1)
    writer.write(RawString(data='from dds'))
    spin_until(executor, lambda: got == ['from dds'])


def test_every_endpoint_carries_its_type_hash_in_user_data(context, raw):
    publications = BuiltinDataReader(raw, BuiltinTopicDcpsPublication)
    node = Node('talker', context=context)
    node.create_publisher(String, 'hashed', 10)
    found = []

    def look():
        for sample in take_valid(publications):
            if sample.topic_name == 'rt/hashed':
                found.append(sample)
        return found
    wait_for(look)
    user_data = found[0].qos[Policy.Userdata].data.decode()
    assert user_data == f'typehash={STRING_HASH};'
    assert found[0].type_name == 'std_msgs::msg::dds_::String_'


def test_ros_discovery_info_names_the_node_and_its_endpoints(context, raw):
    topic = Topic(raw, 'ros_discovery_info', RawParticipantInfo)
    reader = DataReader(raw, topic, ros_qos(Policy.Durability.TransientLocal, depth=1))
    node = Node('graph_node', context=context, namespace='/robot')
    pub = node.create_publisher(String, 'x', 10)
    writer_gid = pub.handle.get_guid().bytes
    infos = []

    def look():
        for info in take_valid(reader):
            for n in info.node_entities_info_seq:
                if n.node_name == 'graph_node':
                    infos.append(n)
        return infos and any(bytes(g.data) == writer_gid for g in infos[-1].writer_gid_seq)
    wait_for(look)
    assert infos[-1].node_namespace == '/robot'


def test_service_answers_a_plain_dds_request_with_its_header(context, executor, raw):
    node = Node('server', context=context)
    executor.add_node(node)
    node.create_service(Trigger, 'trigger',
                        lambda req, resp: Trigger.Response(success=True, message='ok'))
    request_writer = DataWriter(raw, Topic(raw, 'rq/triggerRequest', RawTriggerRequest),
                                ros_qos())
    reply_reader = DataReader(raw, Topic(raw, 'rr/triggerReply', RawTriggerResponse), ros_qos())
    wait_for(lambda: request_writer.get_matched_subscriptions()
             and reply_reader.get_matched_publications())
    request_writer.write(RawTriggerRequest(guid=0x1122334455667788, seq=1,
                                           structure_needs_at_least_one_member=0))
    replies = []
    spin_until(executor, lambda: replies.extend(take_valid(reply_reader)) or replies)
    assert (replies[0].guid, replies[0].seq) == (0x1122334455667788, 1)
    assert replies[0].success and replies[0].message == 'ok'
    assert RawTriggerResponse(guid=0x1122334455667788, seq=1, success=True,
                              message='ok').serialize(use_version_2=False).hex() == \
        '000100008877665544332211010000000000000001000000030000006f6b00'
