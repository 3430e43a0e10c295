"""Build Python message and service classes, with their DDS types, from parsed specs.

What rosidl_generator_py writes out as source, this builds at import time: a class with
__slots__, one property per field whose setter checks the value, the constants as class
attributes, and the attributes the underlay's rclpy uses to put the type on the wire
(_TYPE_NAME, _DDS_TYPE_NAME, _TYPE_HASH, _dds_type, _to_dds, _from_dds).

No `from __future__ import annotations` here: cyclonedds reads the DDS member annotations.
"""
import array
import os
import re

import numpy
from cyclonedds.idl import make_idl_struct
from cyclonedds.idl import types as dds
from cyclonedds.idl.annotations import final

from .fields import make_codec
from .parser import MessageSpec
from .type_hash import EMPTY_MEMBER

# rclpy's switch for the setter checks (rosidl_generator_py reads it once, at import). Jazzy
# checks only when it is '1'; the underlay checks unless it is set to something else, so that
# a wrong value fails where it is assigned.
CHECK_FIELDS = os.environ.get('ROS_PYTHON_CHECK_FIELDS', '1') == '1'


def module_name(pkg: str, kind: str, name: str) -> str:
    """rosidl's module of a type: geometry_msgs/msg/PointStamped -> ..._point_stamped."""
    if kind == 'srv':   # Trigger_Request lives in std_srvs.srv._trigger
        name = re.sub(r'_(Request|Response|Event)$', '', name)
    snake = re.sub(r'(.)([A-Z][a-z]+)', r'\1_\2', name)
    snake = re.sub(r'([a-z0-9])([A-Z])', r'\1_\2', snake).lower()
    return f'{pkg}.{kind}._{snake}'


def make_dds_struct(dds_name: str, members: dict):
    """A keyless @final IdlStruct named dds_name ('pkg::msg::dds_::Type_')."""
    if not members:
        members = {EMPTY_MEMBER.name: dds.uint8}
    return final(make_idl_struct(dds_name.rsplit('::', 1)[1], dds_name, members))


class Message:
    """Base of every generated message class; subclasses set _CODECS and the type attributes."""

    __slots__ = ()
    _CODECS = ()

    def __init__(self, *, check_fields=None, **kwargs):
        self._check_fields = CHECK_FIELDS if check_fields is None else check_fields
        if self._check_fields:
            unknown = [k for k in kwargs if k not in self._fields_and_field_types]
            assert not unknown, \
                'Invalid arguments passed to constructor: %s' % ', '.join(sorted(unknown))
        for codec in self._CODECS:
            name = codec.name
            setattr(self, name, kwargs[name] if name in kwargs else codec.default())

    @classmethod
    def get_fields_and_field_types(cls):
        return dict(cls._fields_and_field_types)

    def __eq__(self, other):
        if not isinstance(other, self.__class__):
            return False
        for codec in self._CODECS:
            a, b = getattr(self, codec.slot), getattr(other, codec.slot)
            if codec.numpy_dtype is not None:
                if not numpy.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    def __repr__(self):
        # As rclpy: numeric sequences print as plain lists, not as array('d', [...]).
        args = []
        for codec in self._CODECS:
            value = getattr(self, codec.slot)
            text = repr(value)
            if isinstance(value, array.array):
                text = text[len("array('X', "):-1] if len(value) else '[]'
            args.append(f'{codec.name}={text}')
        return '%s.%s(%s)' % (self.__module__.rsplit('.', 1)[0], type(self).__name__,
                              ', '.join(args))

    # The wire side. Values from DDS are already well typed, so _from_dds skips the checks.

    def _dds_values(self):
        values = []
        for codec in self._CODECS:
            value = getattr(self, codec.slot)
            values.append(codec.to_dds(value) if codec.to_dds else value)
        return values or [0]

    def _to_dds(self):
        return self._dds_type(*self._dds_values())

    @classmethod
    def _from_dds(cls, sample):
        msg = cls.__new__(cls)
        msg._check_fields = CHECK_FIELDS
        for codec in cls._CODECS:
            value = getattr(sample, codec.name)
            setattr(msg, codec.slot, codec.from_dds(value) if codec.from_dds else value)
        return msg


def _field_property(codec):
    slot, convert = codec.slot, codec.convert

    def getter(self):
        return getattr(self, slot)

    def setter(self, value):
        setattr(self, slot, convert(value, self._check_fields))
    return property(getter, setter, doc=f"Message field '{codec.name}'.")


def make_message_class(spec: MessageSpec, type_hash: str, resolve):
    """resolve('pkg/msg/Name') -> the already built class of a nested type."""
    codecs = tuple(make_codec(f.name, f.type, f.default, resolve) for f in spec.fields)
    dds_name = f'{spec.pkg}::{spec.kind}::dds_::{spec.name}_'
    namespace = {
        '__slots__': tuple(c.slot for c in codecs) + ('_check_fields',),
        '__module__': module_name(spec.pkg, spec.kind, spec.name),
        '__doc__': f"Message class '{spec.name}'.",
        '_CODECS': codecs,
        '_fields_and_field_types': {c.name: c.ros_type for c in codecs},
        'SLOT_TYPES': tuple(c.type for c in codecs),
        '_TYPE_NAME': spec.type_name,
        '_DDS_TYPE_NAME': dds_name,
        '_TYPE_HASH': type_hash,
        '_dds_type': make_dds_struct(dds_name, {c.name: c.dds_type for c in codecs}),
    }
    for constant in spec.constants:
        namespace[constant.name] = constant.value
    for codec in codecs:
        namespace[codec.name] = _field_property(codec)
    return type(spec.name, (Message,), namespace)


class Service:
    """Base of every generated service class: Request, Response and the wire types.

    On the wire a request or reply is the 16-byte header `uint64 client_guid, int64
    sequence_number` followed by the message's own members, as rmw_cyclonedds sends them.
    """

    def __init__(self):
        raise NotImplementedError('Service classes can not be instantiated')

    @classmethod
    def _request_to_dds(cls, request, guid: int, seq: int):
        return cls._dds_request_type(guid, seq, *request._dds_values())

    @classmethod
    def _request_from_dds(cls, sample):
        return cls.Request._from_dds(sample), sample.client_guid, sample.sequence_number

    @classmethod
    def _response_to_dds(cls, response, guid: int, seq: int):
        return cls._dds_response_type(guid, seq, *response._dds_values())

    @classmethod
    def _response_from_dds(cls, sample):
        return cls.Response._from_dds(sample), sample.client_guid, sample.sequence_number


def _wire_struct(message_class):
    members = {'client_guid': dds.uint64, 'sequence_number': dds.int64}
    members.update(message_class._dds_type.__annotations__)
    return make_dds_struct(message_class._DDS_TYPE_NAME, members)


def make_service_class(pkg: str, name: str, request, response, type_hash: str):
    return type(name, (Service,), {
        '__module__': module_name(pkg, 'srv', name),
        '__doc__': f"Service class '{name}'.",
        'Request': request,
        'Response': response,
        '_TYPE_NAME': f'{pkg}/srv/{name}',
        '_TYPE_HASH': type_hash,
        '_dds_request_type': _wire_struct(request),
        '_dds_response_type': _wire_struct(response),
    })
