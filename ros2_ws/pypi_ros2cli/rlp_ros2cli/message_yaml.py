"""Messages <-> YAML for `ros2 topic echo|pub` and `ros2 service call`.

rosidl_runtime_py is not on PyPI, so this is our small equivalent of its message_to_yaml,
message_to_csv and set_message_fields, written on what every generated message class offers:
get_fields_and_field_types() ('uint32', 'string<=8', 'double[9]', 'sequence<uint8>',
'sequence<std_msgs/Header, 3>', ...) and class lookup by name.
"""
import array
import importlib
import sys
from collections import OrderedDict

import numpy
import yaml

PRIMITIVES = {
    'boolean', 'octet', 'char', 'float', 'double', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}


class _Dumper(yaml.SafeDumper):
    """Keeps field order; our own dumper so the global yaml representers stay untouched."""


_Dumper.add_representer(
    OrderedDict, lambda dumper, data: dumper.represent_mapping(
        'tag:yaml.org,2002:map', data.items()))


def get_interface(identifier, kind='msg'):
    """The class named 'pkg/msg/Name' (or 'pkg/Name'); 'pkg/srv/Name' with kind='srv'.

    :raises ValueError: for a malformed name; ModuleNotFoundError or AttributeError for an
        unknown package or type.
    """
    parts = identifier.split('/')
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] not in ('msg', 'srv', 'action'):
        raise ValueError(f"Invalid name '{identifier}'. Expected three parts separated by '/'")
    return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])


def get_message(identifier):
    interface = get_interface(identifier, 'msg')
    if not hasattr(interface, 'get_fields_and_field_types'):
        raise ValueError(f"Expected the full name of a message, got '{identifier}'")
    return interface


class FieldType:
    """One type string of get_fields_and_field_types(), taken apart."""

    def __init__(self, text):
        self.text = text
        self.array = None         # None, 'fixed', 'bounded' or 'unbounded'
        self.size = None
        base = text
        if base.startswith('sequence<') and base.endswith('>'):
            inner = base[len('sequence<'):-1]
            base, _, bound = inner.partition(', ')
            self.array = 'bounded' if bound else 'unbounded'
            self.size = int(bound) if bound else None
        elif base.endswith(']'):
            base, _, size = base[:-1].partition('[')
            self.array, self.size = 'fixed', int(size)
        self.base = base.split('<=')[0]   # 'string<=8' -> 'string'
        self.is_nested = self.base not in PRIMITIVES

    def display_name(self):
        return self.base


def _fields(msg):
    return [(name, FieldType(text)) for name, text in msg.get_fields_and_field_types().items()]


def _abbreviate_array_info(value, field_type):
    name = field_type.display_name()
    if field_type.array == 'fixed':
        return f'<array type: {name}[{field_type.size}]>'
    if field_type.array == 'bounded':
        return f'<sequence type: {name}[{field_type.size}], length: {len(value)}>'
    return f'<sequence type: {name}, length: {len(value)}>'


def message_to_yaml(msg, *, truncate_length=None, no_arr=False, no_str=False,
                    flow_style=False):
    return yaml.dump(
        message_to_ordereddict(msg, truncate_length=truncate_length, no_arr=no_arr,
                               no_str=no_str),
        Dumper=_Dumper, allow_unicode=True, width=sys.maxsize, default_flow_style=flow_style)


def message_to_csv(msg, *, truncate_length=None, no_arr=False, no_str=False):
    def to_string(val, field_type=None):
        if isinstance(val, (list, tuple, array.array, numpy.ndarray)):
            if no_arr and field_type is not None:
                return _abbreviate_array_info(val, field_type)
            items = []
            for i, v in enumerate(val):
                if truncate_length is not None and i >= truncate_length:
                    items.append('...')
                    break
                items.append(to_string(v))
            return ','.join(items)
        if isinstance(val, (bool, bytes, float, int, str, numpy.number)):
            if no_str and isinstance(val, str):
                val = f'<string length: <{len(val)}>>'
            elif isinstance(val, (bytes, str)) and truncate_length is not None \
                    and len(val) > truncate_length:
                val = val[:truncate_length] + (b'...' if isinstance(val, bytes) else '...')
            return str(val)
        return message_to_csv(val, truncate_length=truncate_length, no_arr=no_arr,
                              no_str=no_str)
    return ','.join(to_string(getattr(msg, name), t) for name, t in _fields(msg))


def message_to_ordereddict(msg, *, truncate_length=None, no_arr=False, no_str=False):
    d = OrderedDict()
    for name, field_type in _fields(msg):
        d[name] = _convert_value(getattr(msg, name, None), field_type=field_type,
                                 truncate_length=truncate_length, no_arr=no_arr, no_str=no_str)
    return d


def _convert_value(value, *, field_type=None, truncate_length=None, no_arr=False, no_str=False):
    options = dict(truncate_length=truncate_length, no_arr=no_arr, no_str=no_str)
    if isinstance(value, bytes):
        if truncate_length is not None and len(value) > truncate_length:
            return ''.join(chr(c) for c in value[:truncate_length]) + '...'
        return ''.join(chr(c) for c in value)
    if isinstance(value, str):
        if no_str:
            return f'<string length: <{len(value)}>>'
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
        return value
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        kind = tuple if isinstance(value, tuple) else list
        if no_arr and field_type is not None:
            return _abbreviate_array_info(value, field_type)
        if isinstance(value, (array.array, numpy.ndarray)):
            value = value.tolist()   # plain ints/floats, converted in C
            if truncate_length is None or len(value) <= truncate_length:
                return value
        if truncate_length is not None and len(value) > truncate_length:
            return kind([_convert_value(v, **options) for v in value[:truncate_length]]
                        + ['...'])
        return kind([_convert_value(v, **options) for v in value])
    if isinstance(value, numpy.number):
        return value.item()
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_ordereddict(value, **options)
    return value


def set_message_fields(msg, values):
    """Set the fields of msg from a dict (as parsed from YAML); nested dicts fill nested
    messages, lists of dicts fill sequences of messages.

    :raises AttributeError: for a field the message does not have.
    :raises TypeError: for a value that does not fit its field.
    """
    try:
        items = values.items()
    except AttributeError:
        raise TypeError(f"Value '{values}' is expected to be a dictionary but is a "
                        f'{type(values).__name__}') from None
    field_types = dict(_fields(msg))
    for name, value in items:
        if name not in field_types:
            raise AttributeError(f"'{type(msg).__name__}' message has no field '{name}'")
        setattr(msg, name, _field_value(getattr(msg, name), field_types[name], value))


def _field_value(current, field_type, value):
    if field_type.is_nested:
        cls = get_message(field_type.base)
        if field_type.array:
            return [_filled(cls(), item) for item in value]
        return _filled(cls(), value)
    if isinstance(current, array.array):
        return array.array(current.typecode, value)
    if isinstance(current, numpy.ndarray):
        return numpy.array(value, dtype=current.dtype)
    if field_type.array:
        return [_scalar(field_type.base, item) for item in value]
    return _scalar(field_type.base, value)


def _filled(msg, values):
    set_message_fields(msg, values)
    return msg


def _scalar(base, value):
    """A YAML scalar as the field's Python type (e.g. 1 for a float field is 1.0)."""
    if base in ('float', 'double'):
        return float(value)
    if base == 'boolean':
        if not isinstance(value, bool):
            raise TypeError(f"'{value}' is not a boolean")
        return value
    if base == 'octet':
        return bytes([value]) if isinstance(value, int) else bytes(value)
    if base in ('string', 'wstring'):
        return str(value)
    if base == 'char' or base.startswith(('int', 'uint')):
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"'{value}' is not an integer")
        return value
    return value
