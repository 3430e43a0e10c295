"""Messages to YAML, CSV and ordered dicts, in the text format of `ros2 topic echo`."""
import array
import sys
from collections import OrderedDict

import numpy
import yaml


class _Dumper(yaml.SafeDumper):
    """Keeps field order; our own dumper so the global yaml representers stay untouched."""


_Dumper.add_representer(
    OrderedDict, lambda dumper, data: dumper.represent_mapping(
        'tag:yaml.org,2002:map', data.items()))


def _type_name(t) -> str:
    if t.is_nested:
        return t.base
    if t.is_string:
        return t.base
    return {'float32': 'float', 'float64': 'double', 'bool': 'boolean'}.get(t.base, t.base)


def _abbreviate_array_info(value, field_type) -> str:
    name = _type_name(field_type)
    if field_type.array == 'fixed':
        return f'<array type: {name}[{field_type.size}]>'
    if field_type.array == 'bounded':
        return f'<sequence type: {name}[{field_type.size}], length: {len(value)}>'
    return f'<sequence type: {name}, length: {len(value)}>'


def message_to_yaml(msg, *, truncate_length=None, no_arr=False, no_str=False,
                    flow_style=False) -> str:
    return yaml.dump(
        message_to_ordereddict(msg, truncate_length=truncate_length, no_arr=no_arr,
                               no_str=no_str),
        Dumper=_Dumper, allow_unicode=True, width=sys.maxsize, default_flow_style=flow_style)


def message_to_csv(msg, *, truncate_length=None, no_arr=False, no_str=False) -> str:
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
    return ','.join(to_string(getattr(msg, name), t)
                    for name, t in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES))


def message_to_ordereddict(msg, *, truncate_length=None, no_arr=False,
                           no_str=False) -> OrderedDict:
    d = OrderedDict()
    for name, field_type in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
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
    if isinstance(value, dict):
        return type(value)((_convert_value(k), _convert_value(v, **options))
                           for k, v in value.items())
    if isinstance(value, numpy.number):
        return value.item()
    if not isinstance(value, (bool, float, int)) and value is not None:
        return message_to_ordereddict(value, **options)
    return value


def get_message_slot_types(msg) -> OrderedDict:
    return OrderedDict(zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES))
