"""RIHS01 type hashes, computed as ROS 2 computes them (REP 2011).

rosidl_generator_type_description builds a TypeDescription of the type (its fields, then every
type it references, sorted by name; no defaults, no comments), dumps it as JSON with Python's
default ', ' / ': ' separators and hashes that text with SHA-256. Any difference in key order,
spacing, type ids or capacities gives a different hash, so this follows it exactly.
"""
import hashlib
import json

from .parser import Field, MessageSpec, Type, parse_message

# type_description_interfaces/msg/FieldType.msg, by the IDL name of the base type.
_TYPE_IDS = {
    'nested': 1, 'int8': 2, 'uint8': 3, 'int16': 4, 'uint16': 5, 'int32': 6, 'uint32': 7,
    'int64': 8, 'uint64': 9, 'float32': 10, 'float64': 11, 'bool': 15, 'octet': 16,
    'string': 17, 'wstring': 18, 'bounded_string': 21, 'bounded_wstring': 22,
}
# Added to the element's id for arrays, bounded and unbounded sequences.
_ARRAY_OFFSETS = {None: 0, 'fixed': 48, 'bounded': 96, 'unbounded': 144}

# rosidl gives an empty structure this member (in IDL, and so in the hash and on the wire).
EMPTY_MEMBER = Field('structure_needs_at_least_one_member', Type('uint8'))

# The event message of every service references this type; we have no service_msgs package.
SERVICE_EVENT_INFO = parse_message('service_msgs', 'ServiceEventInfo', """
uint8 REQUEST_SENT = 0
uint8 REQUEST_RECEIVED = 1
uint8 RESPONSE_SENT = 2
uint8 RESPONSE_RECEIVED = 3
uint8 event_type
builtin_interfaces/Time stamp
char[16] client_gid
int64 sequence_number
""")


def _field_type(t: Type) -> dict:
    if t.is_nested:
        key = 'nested'
    elif t.string_bound is not None:
        key = 'bounded_' + t.base
    else:
        key = t.base
    return {
        'type_id': _TYPE_IDS[key] + _ARRAY_OFFSETS[t.array],
        'capacity': t.size if t.array in ('fixed', 'bounded') else 0,
        'string_capacity': t.string_bound or 0,
        'nested_type_name': t.base if t.is_nested else '',
    }


def individual_description(type_name: str, fields) -> dict:
    """One type's own entry: its name and its fields (an empty type gets the placeholder)."""
    fields = list(fields) or [EMPTY_MEMBER]
    return {
        'type_name': type_name,
        'fields': [{'name': f.name, 'type': _field_type(f.type)} for f in fields],
    }


def full_description(top: dict, lookup) -> dict:
    """`top` with every type it references, directly or not; lookup(name) -> individual."""
    seen = {}
    pending = [f['type']['nested_type_name'] for f in top['fields']]
    while pending:
        name = pending.pop()
        if name and name not in seen:
            seen[name] = lookup(name)
            pending.extend(f['type']['nested_type_name'] for f in seen[name]['fields'])
    return {
        'type_description': top,
        'referenced_type_descriptions': [seen[n] for n in sorted(seen)],
    }


def rihs01(description: dict) -> str:
    text = json.dumps(description, ensure_ascii=True, allow_nan=False, separators=(', ', ': '))
    return 'RIHS01_' + hashlib.sha256(text.encode('utf-8')).hexdigest()


def message_hash(spec: MessageSpec, lookup) -> str:
    return rihs01(full_description(individual_description(spec.type_name, spec.fields), lookup))


def service_descriptions(pkg: str, name: str, request: MessageSpec, response: MessageSpec):
    """The individual descriptions ROS adds for a service: the service itself and its event."""
    base = f'{pkg}/srv/{name}'
    event = individual_description(base + '_Event', [
        Field('info', Type('service_msgs/msg/ServiceEventInfo')),
        Field('request', Type(request.type_name, array='bounded', size=1)),
        Field('response', Type(response.type_name, array='bounded', size=1)),
    ])
    service = individual_description(base, [
        Field('request_message', Type(request.type_name)),
        Field('response_message', Type(response.type_name)),
        Field('event_message', Type(base + '_Event')),
    ])
    return service, event
