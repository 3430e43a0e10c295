"""Fill a message from a dict (as parsed from YAML by `ros2 topic pub`)."""
import array
import copy
from functools import partial

import numpy

from .convert import get_message_slot_types
from .utilities import get_message


def set_message_fields(msg, values, expand_header_auto=False, expand_time_now=False):
    """Set the fields of msg from values; nested dicts fill nested messages.

    With expand_header_auto, a Header given as 'auto' (with expand_time_now, a Time given as
    'now') is left to the caller: the returned list holds one setter per such field, to be
    called with the current builtin_interfaces Time.

    :raises AttributeError: for a field the message does not have.
    :raises TypeError: for a value that does not fit its field.
    """
    timestamp_fields = []
    _set_fields(msg, values, timestamp_fields, expand_header_auto, expand_time_now)
    return timestamp_fields


def _set_fields(msg, values, timestamp_fields, expand_header_auto, expand_time_now):
    values = copy.deepcopy(values)
    try:
        items = values.items()
    except AttributeError:
        raise TypeError(f"Value '{values}' is expected to be a dictionary but is a "
                        f'{type(values).__name__}') from None
    slot_types = get_message_slot_types(msg)
    for field_name, field_value in items:
        field = getattr(msg, field_name)
        field_type = type(field)
        qualified = f'{field_type.__module__}.{field_type.__name__}'
        if field_type is array.array:
            value = array.array(field.typecode, field_value)
        elif field_type is numpy.ndarray:
            value = numpy.array(field_value, dtype=field.dtype)
        elif type(field_value) is field_type:
            value = field_value
        elif (qualified == 'std_msgs.msg._header.Header' and field_value == 'auto'
              and expand_header_auto):
            timestamp_fields.append(partial(setattr, field, 'stamp'))
            continue
        elif (qualified == 'builtin_interfaces.msg._time.Time' and field_value == 'now'
              and expand_time_now):
            timestamp_fields.append(partial(setattr, msg, field_name))
            continue
        elif field_type is bytes and isinstance(field_value, int):
            value = bytes([field_value])   # a byte field given as a number, e.g. level: 1
        else:
            try:
                value = field_type(field_value)
            except TypeError:
                value = field_type()
                _set_fields(value, field_value, timestamp_fields, expand_header_auto,
                            expand_time_now)
        slot_type = slot_types[field_name]
        if slot_type.array and slot_type.is_nested:
            element_class = get_message(slot_type.base)
            for n in range(len(value)):
                submsg = element_class()
                _set_fields(submsg, value[n], timestamp_fields, expand_header_auto,
                            expand_time_now)
                value[n] = submsg
        setattr(msg, field_name, value)
