"""The underlay's message classes behave as rclpy's generated ones (rosidl_generator_py)."""
import array
import copy
import hashlib
import os
import pickle
import subprocess
import sys
from collections import OrderedDict

import numpy
import pytest

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, Vector3
from rclpy.serialization import deserialize_message, serialize_message
from rmw_dds_common.msg import NodeEntitiesInfo
from rosidl_runtime_py import message_to_ordereddict, message_to_yaml, set_message_fields
from rosidl_runtime_py.utilities import get_interface, get_message, get_service
from sensor_msgs.msg import CameraInfo, Image, JointState, RegionOfInterest
from std_msgs.msg import (Bool, Empty, Float32, Float64, Float64MultiArray, Header,
                          MultiArrayDimension, MultiArrayLayout, String, UInt32)
from std_srvs.srv import Empty as EmptySrv
from std_srvs.srv import SetBool, Trigger


# --- constructors and defaults ---------------------------------------------------------

def test_defaults():
    assert String().data == ''
    assert Bool().data is False
    assert Float64().data == 0.0 and isinstance(Float64().data, float)
    assert UInt32().data == 0
    assert Time() == Time(sec=0, nanosec=0)
    assert Duration().sec == 0
    image = Image()
    assert image.header == Header() and image.encoding == '' and image.step == 0
    assert image.data == array.array('B') and isinstance(image.data, array.array)
    joints = JointState()
    assert joints.name == [] and joints.position == array.array('d')
    info = CameraInfo()
    assert info.d == array.array('d')
    assert isinstance(info.k, numpy.ndarray) and info.k.dtype == numpy.float64
    assert (info.k.shape, info.r.shape, info.p.shape) == ((9,), (9,), (12,))
    assert not info.k.any()
    assert info.roi == RegionOfInterest()
    assert Float64MultiArray().layout == MultiArrayLayout(dim=[], data_offset=0)
    assert PointStamped().point == Point(x=0.0, y=0.0, z=0.0)


def test_keyword_constructor_and_unknown_field():
    msg = JointState(name=['a', 'b'], position=[1.0, 2.0])
    assert msg.name == ['a', 'b']
    assert msg.position == array.array('d', [1.0, 2.0])
    with pytest.raises(AssertionError, match='Invalid arguments passed to constructor: bogus'):
        String(bogus=1)


def test_defaults_are_not_shared_between_instances():
    a, b = JointState(), JointState()
    a.name.append('x')
    a.header.frame_id = 'f'
    assert b.name == [] and b.header.frame_id == ''


def test_slots_reject_new_attributes():
    with pytest.raises(AttributeError):
        String().other = 1


# --- wrong types are rejected when assigned, as rclpy does ------------------------------

@pytest.mark.parametrize('make', [
    lambda: String(data=5),
    lambda: Bool(data=1),
    lambda: Float64(data=1),            # rclpy wants a float, not an int
    lambda: Float32(data=3.5e38),       # out of float32 range
    lambda: UInt32(data=-1),
    lambda: UInt32(data=2**32),
    lambda: Time(sec=2**31),
    lambda: Header(stamp=5),
    lambda: Header(stamp=Duration()),
    lambda: JointState(name='abc'),
    lambda: JointState(name=[1]),
    lambda: JointState(position=[1]),
    lambda: Image(data=[256]),
    lambda: Image(data=[-1]),
    lambda: Image(data='abc'),
    lambda: Image(data=array.array('H', [1])),
    lambda: Image(data=numpy.array([1.5])),
    lambda: CameraInfo(k=[0.0] * 8),
    lambda: CameraInfo(k=numpy.zeros(9, numpy.float32)),
    lambda: DiagnosticStatus(level=1),
    lambda: DiagnosticArray(status=[KeyValue()]),
    lambda: NodeEntitiesInfo(node_name='n' * 257),
])
def test_wrong_value_in_constructor_raises_assertion(make):
    with pytest.raises(AssertionError):
        make()


def test_wrong_value_on_assignment_raises_and_keeps_old_value():
    msg = String(data='ok')
    with pytest.raises(AssertionError, match="The 'data' field must be of type 'str'"):
        msg.data = 5
    assert msg.data == 'ok'
    point = Point()
    with pytest.raises(AssertionError):
        point.x = 'a'
    point.x = 1.5
    assert point.x == 1.5


def test_nan_and_inf_are_valid_floats():
    # perception publishes NaN when the laser spot is not seen.
    point = Point(x=float('nan'), y=float('inf'), z=-float('inf'))
    back = deserialize_message(serialize_message(point), Point)
    assert back.x != back.x and back.y == float('inf') and back.z == -float('inf')
    assert Float32(data=float('nan')).data != Float32(data=float('nan')).data


def test_check_fields_false_skips_the_checks_but_still_converts():
    # rclpy's check_fields=False (Iron and later): no assertions, same stored types.
    msg = JointState(check_fields=False, position=[1, 2])
    assert msg.position == array.array('d', [1.0, 2.0])
    msg.name = 'not checked'
    assert msg.name == 'not checked'
    with pytest.raises(TypeError):
        String('positional')


def test_ros_python_check_fields_env_turns_checks_off():
    code = 'from std_msgs.msg import String; print(String(data=5).data)'
    env = dict(os.environ, ROS_PYTHON_CHECK_FIELDS='0')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         check=True, timeout=60)
    assert out.stdout.strip() == '5'


def test_bounded_string_accepts_up_to_its_bound():
    assert NodeEntitiesInfo(node_name='n' * 256).node_name == 'n' * 256
    assert NodeEntitiesInfo.get_fields_and_field_types()['node_name'] == 'string<=256'


# --- Image.data: the inputs rclpy users pass, read back as array('B') ----------------

@pytest.mark.parametrize('value', [
    b'\x01\x02\x03\xff',
    bytearray(b'\x01\x02\x03\xff'),
    array.array('B', [1, 2, 3, 255]),
    [1, 2, 3, 255],
    (1, 2, 3, 255),
    numpy.array([1, 2, 3, 255], numpy.uint8),
    numpy.array([[1, 2], [3, 255]], numpy.uint8),
    numpy.array([[1, 3], [2, 255]], numpy.uint8).T,    # not C-contiguous: copied in C order
    numpy.array([1, 2, 3, 255], numpy.int64),
])
def test_image_data_inputs_read_back_as_array(value):
    msg = Image(data=value)
    assert isinstance(msg.data, array.array) and msg.data.typecode == 'B'
    assert msg.data.tolist() == [1, 2, 3, 255]
    msg2 = Image()
    msg2.data = value
    assert msg2.data == msg.data


def test_image_data_keeps_the_callers_array_as_rclpy_does():
    data = array.array('B', [1, 2])
    assert Image(data=data).data is data


def test_rgb8_640x480_round_trip_is_byte_identical():
    rng = numpy.random.default_rng(7)
    pixels = rng.integers(0, 256, (480, 640, 3), dtype=numpy.uint8)
    msg = Image(header=Header(stamp=Time(sec=3, nanosec=4), frame_id='camera'), height=480,
                width=640, encoding='rgb8', is_bigendian=0, step=640 * 3, data=pixels)
    assert len(msg.data) == 640 * 480 * 3
    data = serialize_message(msg)
    back = deserialize_message(data, Image)
    assert back == msg
    assert hashlib.sha256(back.data).hexdigest() == hashlib.sha256(pixels.tobytes()).hexdigest()
    assert numpy.array_equal(numpy.frombuffer(back.data, numpy.uint8).reshape(480, 640, 3),
                             pixels)
    assert Image._from_dds(msg._to_dds()) == msg


# --- other field kinds -----------------------------------------------------------------

def test_fixed_arrays_are_numpy_and_sequences_are_arrays():
    k = [float(i) for i in range(9)]
    info = CameraInfo(d=[0.1, 0.2], k=k)
    assert isinstance(info.k, numpy.ndarray) and info.k.tolist() == k
    assert info.d == array.array('d', [0.1, 0.2])
    back = deserialize_message(serialize_message(info), CameraInfo)
    assert back == info and isinstance(back.p, numpy.ndarray) and back.p.shape == (12,)
    assert back != CameraInfo(d=[0.1, 0.2])


def test_float64_multi_array_round_trip():
    msg = Float64MultiArray(
        layout=MultiArrayLayout(dim=[MultiArrayDimension(label='x', size=2, stride=2)]),
        data=[1.0, -2.5])
    back = deserialize_message(serialize_message(msg), Float64MultiArray)
    assert back == msg and back.data.typecode == 'd'
    assert back.layout.dim[0].label == 'x'


def test_constants_are_class_attributes():
    assert (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR,
            DiagnosticStatus.STALE) == (b'\x00', b'\x01', b'\x02', b'\x03')
    status = DiagnosticStatus(level=DiagnosticStatus.ERROR, name='motor',
                              values=[KeyValue(key='t', value='80')])
    assert status.OK == b'\x00'
    back = deserialize_message(serialize_message(DiagnosticArray(status=[status])),
                               DiagnosticArray)
    assert back.status[0].level == DiagnosticStatus.ERROR
    assert back.status[0].values == [KeyValue(key='t', value='80')]


def test_field_names_and_types():
    assert Image.get_fields_and_field_types() == {
        'header': 'std_msgs/Header', 'height': 'uint32', 'width': 'uint32',
        'encoding': 'string', 'is_bigendian': 'uint8', 'step': 'uint32',
        'data': 'sequence<uint8>'}
    fields = CameraInfo.get_fields_and_field_types()
    assert (fields['d'], fields['k'], fields['p']) == ('sequence<double>', 'double[9]',
                                                       'double[12]')
    assert JointState.get_fields_and_field_types()['name'] == 'sequence<string>'
    assert Bool.get_fields_and_field_types() == {'data': 'boolean'}
    assert Float32.get_fields_and_field_types() == {'data': 'float'}
    assert DiagnosticStatus.get_fields_and_field_types()['level'] == 'octet'
    assert Empty.get_fields_and_field_types() == {}
    assert len(Image.SLOT_TYPES) == 7
    assert Image.__slots__ == ('_header', '_height', '_width', '_encoding', '_is_bigendian',
                               '_step', '_data', '_check_fields')


def test_equality_and_repr():
    assert String(data='hi') == String(data='hi')
    assert String(data='hi') != String(data='ho')
    assert String(data='hi') != Bool()
    assert repr(String(data='hi')) == "std_msgs.msg.String(data='hi')"
    assert repr(Empty()) == 'std_msgs.msg.Empty()'
    assert repr(JointState(name=['a'], position=[1.5])) == (
        "sensor_msgs.msg.JointState(header=std_msgs.msg.Header(stamp=builtin_interfaces.msg."
        "Time(sec=0, nanosec=0), frame_id=''), name=['a'], position=[1.5], velocity=[], "
        "effort=[])")
    assert Vector3(x=1.0) == Vector3(x=1.0, y=0.0, z=0.0)


def test_import_paths_copy_and_pickle():
    from std_msgs.msg._string import String as String2
    from std_srvs.srv._trigger import Trigger_Request
    assert String2 is String and Trigger_Request is Trigger.Request
    msg = JointState(name=['a'], position=[1.0])
    assert copy.deepcopy(msg) == msg and copy.deepcopy(msg) is not msg
    assert pickle.loads(pickle.dumps(msg)) == msg


# --- services --------------------------------------------------------------------------

def test_service_classes():
    assert Trigger._TYPE_NAME == 'std_srvs/srv/Trigger'
    assert Trigger.Request._TYPE_NAME == 'std_srvs/srv/Trigger_Request'
    assert Trigger.Response._TYPE_NAME == 'std_srvs/srv/Trigger_Response'
    assert Trigger.Response(success=True, message='done').message == 'done'
    assert SetBool.Request(data=True).data is True
    assert EmptySrv.Request() == EmptySrv.Request()
    assert EmptySrv._dds_response_type.__idl_typename__ == 'std_srvs::srv::dds_::Empty_Response_'
    with pytest.raises(NotImplementedError):
        Trigger()


# --- rclpy.serialization errors ----------------------------------------------------------

def test_serialize_rejects_non_messages():
    with pytest.raises(TypeError):
        serialize_message('not a message')
    with pytest.raises(TypeError):
        deserialize_message(b'\x00\x01\x00\x00', str)


# --- rosidl_runtime_py -----------------------------------------------------------------

def test_get_message_and_service():
    assert get_message('std_msgs/msg/String') is String
    assert get_message('std_msgs/String') is String
    assert get_message('sensor_msgs/msg/Image') is Image
    assert get_service('std_srvs/srv/Trigger') is Trigger
    assert get_service('std_srvs/SetBool') is SetBool
    assert get_interface('geometry_msgs/msg/Point') is Point
    with pytest.raises(ValueError):
        get_message('String')
    with pytest.raises(AttributeError):
        get_message('std_msgs/msg/NoSuchType')
    with pytest.raises(ModuleNotFoundError):
        get_message('no_such_pkg/msg/String')
    with pytest.raises(ValueError):
        get_message('std_srvs/srv/Trigger')


def test_set_message_fields_from_yaml_dict():
    msg = JointState()
    set_message_fields(msg, {'header': {'frame_id': 'base', 'stamp': {'sec': 2}},
                             'name': ['a', 'b'], 'position': [1, 2.5]})
    assert msg.header.frame_id == 'base' and msg.header.stamp.sec == 2
    assert msg.position == array.array('d', [1.0, 2.5])
    diag = DiagnosticArray()
    set_message_fields(diag, {'status': [{'name': 'n', 'level': 2,
                                          'values': [{'key': 'k', 'value': 'v'}]}]})
    assert diag.status[0].level == DiagnosticStatus.ERROR
    assert diag.status[0].values == [KeyValue(key='k', value='v')]
    f = Float64()
    set_message_fields(f, {'data': 3})
    assert f.data == 3.0 and isinstance(f.data, float)
    info = CameraInfo()
    set_message_fields(info, {'k': [1, 0, 0, 0, 1, 0, 0, 0, 1]})
    assert info.k.tolist() == [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    with pytest.raises(AttributeError):
        set_message_fields(String(), {'nope': 1})


def test_set_message_fields_header_auto():
    msg = PointStamped()
    setters = set_message_fields(msg, {'header': 'auto', 'point': {'x': 1.0}},
                                 expand_header_auto=True)
    assert len(setters) == 1 and msg.point.x == 1.0
    setters[0](Time(sec=5, nanosec=6))
    assert msg.header.stamp == Time(sec=5, nanosec=6)


def test_message_to_yaml_matches_ros2_topic_echo():
    assert message_to_yaml(String(data='hi')) == 'data: hi\n'
    assert message_to_yaml(Header(frame_id='cam')) == (
        'stamp:\n  sec: 0\n  nanosec: 0\nframe_id: cam\n')
    assert message_to_yaml(JointState(name=['a'], position=[1.5])) == (
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\nname:\n- a\n"
        'position:\n- 1.5\nvelocity: []\neffort: []\n')
    image = Image(data=list(range(5)))
    assert message_to_yaml(image).endswith('data:\n- 0\n- 1\n- 2\n- 3\n- 4\n')
    assert message_to_yaml(image, truncate_length=2).endswith("data:\n- 0\n- 1\n- '...'\n")
    assert message_to_yaml(CameraInfo(), no_arr=True).count('<array type: double[9]>') == 2


def test_message_to_ordereddict():
    d = message_to_ordereddict(PointStamped(point=Point(x=1.0)))
    assert isinstance(d, OrderedDict) and list(d) == ['header', 'point']
    assert d['point'] == OrderedDict([('x', 1.0), ('y', 0.0), ('z', 0.0)])
    assert message_to_ordereddict(CameraInfo())['k'] == [0.0] * 9
