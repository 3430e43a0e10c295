"""The underlay's messages on the wire are ROS 2 Jazzy's, byte for byte and hash for hash.

The vectors and hashes below were measured against a real Jazzy (rclpy 7.1.3 on
rmw_cyclonedds_cpp); see ROS2_WIRE_FACTS.md in the shared design notes. If one of these
fails, a ROS 2 node and an underlay node no longer understand each other.
"""
import pytest
from cyclonedds.idl import IdlStruct

from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message
from rmw_dds_common.msg import Gid, NodeEntitiesInfo, ParticipantEntitiesInfo
from rosidl_runtime_py.utilities import get_interface
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Empty, Header, String
from std_srvs.srv import SetBool, Trigger

HEADER = dict(stamp=dict(sec=1700000000, nanosec=5), frame_id='cam')
GUID, SEQ = 0x1122334455667788, 1

MESSAGE_VECTORS = {
    'string': (lambda: String(data='hi'), '0001000003000000686900'),
    'image': (
        lambda: Image(header=_header(), height=1, width=2, encoding='mono8', is_bigendian=0,
                      step=2, data=[7, 9]),
        '0001000000f15365050000000400000063616d000100000002000000060000006d6f6e6f38000000'
        '02000000020000000709'),
    'joint_state': (
        lambda: JointState(header=_header(), name=['a'], position=[1.5], velocity=[],
                           effort=[]),
        '0001000000f15365050000000400000063616d000100000002000000610000000100000000000000'
        '0000f83f0000000000000000'),
}
TRIGGER_REQUEST = '000100008877665544332211010000000000000000'
TRIGGER_RESPONSE = '000100008877665544332211010000000000000001000000030000006f6b00'

TYPE_HASHES = {
    'builtin_interfaces/msg/Time':
        'b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197',
    'std_msgs/msg/Header': 'f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01',
    'std_msgs/msg/String': 'df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18',
    'std_msgs/msg/Bool': 'feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9',
    'std_msgs/msg/Float32': '7170d3d8f841f7be3172ce5f4f59f3a4d7f63b0447e8b33327601ad64d83d6e2',
    'std_msgs/msg/Float64': '705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a',
    'std_msgs/msg/UInt32': 'a5c874829b752bc5fa190024b0ad76f578cc278271e855c7d02a818b3516fb4a',
    'std_msgs/msg/Empty': '20b625256f32d5dbc0d04fee44f43c41e51c70d3502f84b4a08e7a9c26a96312',
    'std_msgs/msg/Float64MultiArray':
        '1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f',
    'sensor_msgs/msg/Image': 'd31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47',
    'sensor_msgs/msg/JointState':
        'a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e',
    'sensor_msgs/msg/CameraInfo':
        'b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275',
    'geometry_msgs/msg/Point': '6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881',
    'geometry_msgs/msg/PointStamped':
        '4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897',
    'geometry_msgs/msg/Vector3':
        'cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d',
    'std_srvs/srv/Trigger_Request':
        'd010825374ce8918e72bfd826c82603e60f45419e932ea976f807b74a863a199',
    'std_srvs/srv/Trigger_Response':
        '2d946c21e2fc3f1e9ca6986a8191d85fcc70097a8bb7771a053564bc47009cdf',
    'std_srvs/srv/SetBool_Request':
        'c62fbb99d94e1b25e8ef9e109f9581956bb1b3361a45a4e5810c36a90d29932e',
    'std_srvs/srv/SetBool_Response':
        'd0814e7f7b4880ab77e9c57426c7aa1562ab69f11eef8e2e968812f9cbd0b059',
    'std_srvs/srv/Empty_Request':
        '458eaf200a3f63d9cc53d19436edebc0c140ef4c93ca75d5bd4ce19fd7759e35',
    'std_srvs/srv/Empty_Response':
        '0a2858b3f60df644a61d0fa44cfc923a3d3628e0ad9c8ad8534b1a2c92a413dc',
    'rmw_dds_common/msg/ParticipantEntitiesInfo':
        '91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e',
}


def _header():
    return Header(stamp=Time(sec=HEADER['stamp']['sec'], nanosec=HEADER['stamp']['nanosec']),
                  frame_id=HEADER['frame_id'])


def _message_class(type_name):
    pkg, kind, name = type_name.split('/')
    if kind == 'srv':
        service, _, part = name.rpartition('_')
        return getattr(get_interface(f'{pkg}/srv/{service}'), part)
    return get_interface(type_name)


@pytest.mark.parametrize('case', sorted(MESSAGE_VECTORS))
def test_serialized_bytes_match_ros2(case):
    make, expected = MESSAGE_VECTORS[case]
    msg = make()
    data = serialize_message(msg)
    assert data.hex() == expected
    assert data[:4] == b'\x00\x01\x00\x00'   # CDR_LE, plain CDR (XCDR1)
    back = deserialize_message(data, type(msg))
    assert back == msg
    assert serialize_message(back) == data


def test_joint_state_float64_is_8_aligned_as_in_xcdr1():
    sample = MESSAGE_VECTORS['joint_state'][0]()._to_dds()
    assert sample.serialize(use_version_2=False).hex() == MESSAGE_VECTORS['joint_state'][1]
    # XCDR2 aligns float64 to 4 only, so the two encodings differ: ROS 2 uses XCDR1.
    assert sample.serialize(use_version_2=True)[4:] != sample.serialize(use_version_2=False)[4:]


def test_trigger_request_and_response_on_the_wire():
    request = Trigger._request_to_dds(Trigger.Request(), GUID, SEQ)
    assert isinstance(request, Trigger._dds_request_type)
    data = request.serialize(use_version_2=False)
    assert data.hex() == TRIGGER_REQUEST
    req, guid, seq = Trigger._request_from_dds(Trigger._dds_request_type.deserialize(data))
    assert (req, guid, seq) == (Trigger.Request(), GUID, SEQ)

    response = Trigger._response_to_dds(Trigger.Response(success=True, message='ok'), GUID, SEQ)
    data = response.serialize(use_version_2=False)
    assert data.hex() == TRIGGER_RESPONSE
    resp, guid, seq = Trigger._response_from_dds(Trigger._dds_response_type.deserialize(data))
    assert resp == Trigger.Response(success=True, message='ok')
    assert (guid, seq) == (GUID, SEQ)


def test_service_wire_types_carry_the_request_header_first():
    for wire, part in ((SetBool._dds_request_type, 'Request'),
                       (SetBool._dds_response_type, 'Response')):
        assert wire.__idl_typename__ == f'std_srvs::srv::dds_::SetBool_{part}_'
        assert wire.__idl_annotations__['extensibility'] == 'final'
        members = list(wire.__annotations__)
        assert members[:2] == ['client_guid', 'sequence_number']
        assert members[2:] == list(getattr(SetBool, part).get_fields_and_field_types())
    sample = SetBool._request_to_dds(SetBool.Request(data=True), 7, 9)
    assert sample.serialize(use_version_2=False).hex() == '00010000' + '07' + '00' * 7 + \
        '09' + '00' * 7 + '01'


@pytest.mark.parametrize('type_name', sorted(TYPE_HASHES))
def test_type_hash_matches_ros2(type_name):
    assert _message_class(type_name)._TYPE_HASH == 'RIHS01_' + TYPE_HASHES[type_name]


def test_service_type_hash_matches_ros2():
    # From Jazzy's generated std_srvs set_bool__description.c: a service's hash also covers
    # its event message (service_msgs/ServiceEventInfo, bounded sequences of <= 1).
    assert SetBool._TYPE_HASH == \
        'RIHS01_abe9e4bb6b41b40e6789712c00ec8871923e089af3f667a79992a428cff2da0a'
    assert SetBool._TYPE_NAME == 'std_srvs/srv/SetBool'


def test_dds_type_names_and_structure():
    assert String._TYPE_NAME == 'std_msgs/msg/String'
    assert String._DDS_TYPE_NAME == 'std_msgs::msg::dds_::String_'
    assert issubclass(Image._dds_type, IdlStruct)
    assert Image._dds_type.__idl_typename__ == 'sensor_msgs::msg::dds_::Image_'
    assert Header._dds_type.__idl_typename__ == 'std_msgs::msg::dds_::Header_'
    assert Image._dds_type.__annotations__['header'] is Header._dds_type
    for cls in (String, Image, Header, Time, CameraInfo, ParticipantEntitiesInfo):
        assert cls._dds_type.__idl_annotations__['extensibility'] == 'final'
        cls._dds_type.__idl__.populate()
        assert cls._dds_type.__idl__.keyless   # ROS types have no key
    assert list(Empty._dds_type.__annotations__) == ['structure_needs_at_least_one_member']
    assert serialize_message(Empty()).hex() == '0001000000'
    assert Trigger.Request._DDS_TYPE_NAME == 'std_srvs::srv::dds_::Trigger_Request_'


def test_participant_entities_info_round_trip():
    gid = Gid(data=list(range(16)))
    info = ParticipantEntitiesInfo(gid=gid, node_entities_info_seq=[NodeEntitiesInfo(
        node_namespace='/', node_name='talker', reader_gid_seq=[], writer_gid_seq=[gid, gid])])
    assert ParticipantEntitiesInfo._DDS_TYPE_NAME == \
        'rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_'
    data = serialize_message(info)
    # The Gid is 16 raw bytes (char[16]), then one node entry.
    assert data[4:20] == bytes(range(16))
    assert data[20:24] == b'\x01\x00\x00\x00'
    back = deserialize_message(data, ParticipantEntitiesInfo)
    assert back == info
    assert back.node_entities_info_seq[0].writer_gid_seq[1].data.tolist() == list(range(16))
    assert Gid(data=bytes(range(16))) == gid   # a DDS GUID's 16 bytes are accepted as such
