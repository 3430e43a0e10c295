"""rclpy.serialization: a message to and from the bytes rclpy gives (CDR_LE header + XCDR1)."""
from cyclonedds.idl._support import Endianness


def _dds_type_of(msg_type):
    dds_type = getattr(msg_type, '_dds_type', None)
    if dds_type is None or not hasattr(msg_type, '_from_dds'):
        raise TypeError(f'{msg_type!r} is not a ROS message type')
    return dds_type


def serialize_message(message) -> bytes:
    _dds_type_of(type(message))
    return message._to_dds().serialize(use_version_2=False, endianness=Endianness.Little)


def deserialize_message(serialized_message: bytes, message_type):
    dds_type = _dds_type_of(message_type)
    return message_type._from_dds(dds_type.deserialize(serialized_message))
