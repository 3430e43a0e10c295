"""Parse ROS 2 .msg and .srv texts into plain data: types, fields and constants.

Types are normalised the way rosidl_adapter turns a .msg into IDL, because the type hash and
the Python classes are both defined on the IDL form: `char` is uint8, `byte` is octet, float32
and float64 keep their .msg names here and are mapped where needed.
"""
import re
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

PRIMITIVES = (
    'bool', 'octet', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64',
    'float32', 'float64', 'string', 'wstring',
)
_MSG_ALIASES = {'byte': 'octet', 'char': 'uint8'}

_TYPE_RE = re.compile(
    r'^(?P<base>[A-Za-z][\w/]*)(?:<=(?P<strbound>\d+))?(?P<arr>\[(?P<le><=)?(?P<size>\d*)\])?$')
_NAME_RE = re.compile(r'^[a-z][a-z0-9_]*$')
_CONST_RE = re.compile(r'^[A-Z][A-Z0-9_]*$')


@dataclass(frozen=True)
class Type:
    """One field type. `base` is a primitive name or a nested 'pkg/msg/Name'."""

    base: str
    string_bound: Optional[int] = None     # string<=N
    array: Optional[str] = None            # None, 'fixed', 'bounded' or 'unbounded'
    size: Optional[int] = None             # element count (fixed) or bound (bounded)

    @property
    def is_nested(self):
        return '/' in self.base

    @property
    def is_string(self):
        return self.base in ('string', 'wstring')

    def element(self):
        """The type of one element of an array/sequence type."""
        return Type(self.base, self.string_bound)

    def ros_name(self):
        """The spelling rclpy uses in get_fields_and_field_types()."""
        base = self.base
        if self.is_nested:
            pkg, _, name = base.split('/')
            base = f'{pkg}/{name}'
        elif base == 'float32':
            base = 'float'
        elif base == 'float64':
            base = 'double'
        elif base == 'bool':
            base = 'boolean'
        if self.string_bound is not None:
            base += f'<={self.string_bound}'
        if self.array == 'fixed':
            return f'{base}[{self.size}]'
        if self.array == 'bounded':
            return f'sequence<{base}, {self.size}>'
        if self.array == 'unbounded':
            return f'sequence<{base}>'
        return base


@dataclass(frozen=True)
class Field:
    name: str
    type: Type
    default: object = None   # the parsed default value, or None


@dataclass(frozen=True)
class Constant:
    name: str
    type: Type
    value: object


@dataclass
class MessageSpec:
    pkg: str
    kind: str                # 'msg' or 'srv' (for a service's _Request/_Response)
    name: str
    fields: List[Field] = field(default_factory=list)
    constants: List[Constant] = field(default_factory=list)

    @property
    def type_name(self):
        return f'{self.pkg}/{self.kind}/{self.name}'


def parse_type(text: str, pkg: str) -> Type:
    m = _TYPE_RE.match(text)
    if not m:
        raise ValueError(f'invalid type {text!r}')
    base = _MSG_ALIASES.get(m['base'], m['base'])
    if base not in PRIMITIVES:
        parts = base.split('/')
        if len(parts) == 1:
            parts = ['std_msgs', 'Header'] if base == 'Header' else [pkg, base]
        if len(parts) == 2:
            parts = [parts[0], 'msg', parts[1]]
        base = '/'.join(parts)
    string_bound = int(m['strbound']) if m['strbound'] else None
    if string_bound is not None and base not in ('string', 'wstring'):
        raise ValueError(f'only strings can be bounded: {text!r}')
    array = size = None
    if m['arr']:
        if m['size']:
            array, size = ('bounded' if m['le'] else 'fixed'), int(m['size'])
        elif m['le']:
            raise ValueError(f'bounded sequence without a bound: {text!r}')
        else:
            array = 'unbounded'
    return Type(base, string_bound, array, size)


def parse_value(type_: Type, text: str):
    """A constant or default value, as rosidl_generator_py holds it in Python."""
    text = text.strip()
    if type_.array:
        items = [i for i in text.strip('[]').split(',') if i.strip()]
        return [parse_value(type_.element(), i) for i in items]
    base = type_.base
    if base == 'bool':
        if text.lower() in ('true', '1'):
            return True
        if text.lower() in ('false', '0'):
            return False
        raise ValueError(f'invalid bool {text!r}')
    if base == 'octet':
        return bytes([int(text, 0)])
    if base.startswith(('int', 'uint')):
        return int(text, 0)
    if base.startswith('float'):
        return float(text)
    if type_.is_string:
        if len(text) >= 2 and text[0] == text[-1] and text[0] in '"\'':
            text = text[1:-1]
        return text
    raise ValueError(f'{base} cannot have a value')


def _strip_comment(line: str) -> str:
    # A '#' inside a quoted string value is not a comment.
    quote = None
    for i, c in enumerate(line):
        if quote:
            if c == quote:
                quote = None
        elif c in '"\'':
            quote = c
        elif c == '#':
            return line[:i]
    return line


def parse_message(pkg: str, name: str, text: str, kind: str = 'msg') -> MessageSpec:
    spec = MessageSpec(pkg, kind, name)
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = _strip_comment(raw).strip()
        if not line:
            continue
        try:
            type_text, rest = line.split(None, 1)
            type_ = parse_type(type_text, pkg)
            if '=' in rest.split()[0] or re.match(r'^\w+\s*=', rest):
                cname, value = (s.strip() for s in rest.split('=', 1))
                if not _CONST_RE.match(cname) or type_.array or type_.is_nested:
                    raise ValueError(f'invalid constant {cname!r}')
                spec.constants.append(Constant(cname, type_, parse_value(type_, value)))
                continue
            parts = rest.split(None, 1)
            fname = parts[0]
            if not _NAME_RE.match(fname):
                raise ValueError(f'invalid field name {fname!r}')
            default = parse_value(type_, parts[1]) if len(parts) > 1 else None
            spec.fields.append(Field(fname, type_, default))
        except ValueError as e:
            raise ValueError(f'{pkg}/{kind}/{name} line {lineno}: {e}') from None
    return spec


def parse_service(pkg: str, name: str, text: str) -> Tuple[MessageSpec, MessageSpec]:
    lines = text.splitlines()
    seps = [i for i, line in enumerate(lines) if line.strip() == '---']
    if len(seps) != 1:
        raise ValueError(f'{pkg}/srv/{name}: expected exactly one --- separator')
    request = '\n'.join(lines[:seps[0]])
    response = '\n'.join(lines[seps[0] + 1:])
    return (parse_message(pkg, name + '_Request', request, 'srv'),
            parse_message(pkg, name + '_Response', response, 'srv'))
