"""How one message field behaves in Python and on the wire.

A FieldCodec holds, for one field: its default, the check its setter does (AssertionError on a
wrong value, as rosidl_generator_py's setters do), the cyclonedds type of its DDS member and
the conversions between the Python value and the DDS value. Values are held as rclpy holds
them: numeric sequences as array.array, numeric fixed arrays as numpy arrays, other sequences as
lists. uint8 sequences travel as `bytes`, which cyclonedds copies in one go.

No `from __future__ import annotations` here: cyclonedds reads the DDS member annotations.
"""
import array
import math
from collections import UserList, UserString
from collections.abc import Sequence, Set

import numpy
from cyclonedds.idl import types as dds

from .parser import Type

_INT_RANGES = {
    'int8': (-2**7, 2**7), 'uint8': (0, 2**8), 'int16': (-2**15, 2**15), 'uint16': (0, 2**16),
    'int32': (-2**31, 2**31), 'uint32': (0, 2**32), 'int64': (-2**63, 2**63),
    'uint64': (0, 2**64),
}
_FLOAT_MAX = {'float32': 3.402823466e+38, 'float64': 1.7976931348623157e+308}
# array.array type codes and numpy dtypes rosidl_generator_py uses.
_TYPECODES = {
    'int8': 'b', 'uint8': 'B', 'int16': 'h', 'uint16': 'H', 'int32': 'i', 'uint32': 'I',
    'int64': 'q', 'uint64': 'Q', 'float32': 'f', 'float64': 'd',
}
_DDS_SCALARS = {
    'bool': bool, 'octet': dds.uint8, 'int8': dds.int8, 'uint8': dds.uint8, 'int16': dds.int16,
    'uint16': dds.uint16, 'int32': dds.int32, 'uint32': dds.uint32, 'int64': dds.int64,
    'uint64': dds.uint64, 'float32': dds.float32, 'float64': dds.float64, 'string': str,
}


def element_check(t: Type, resolve):
    """(predicate on one element, text describing a valid element) for a non-array type."""
    base = t.base
    if t.is_nested:
        cls = resolve(base)
        return (lambda v: isinstance(v, cls)), f"of type '{cls.__name__}'"
    if base == 'bool':
        return (lambda v: isinstance(v, bool)), "of type 'bool'"
    if base == 'octet':
        return ((lambda v: isinstance(v, (bytes, bytearray)) and len(v) == 1),
                "of type 'bytes' or 'ByteString' with length 1")
    if t.is_string:
        if t.string_bound is None:
            return (lambda v: isinstance(v, str)), "of type 'str'"
        n = t.string_bound
        return ((lambda v: isinstance(v, str) and len(v) <= n),
                f"of type 'str' and length not greater than {n}")
    if base in _INT_RANGES:
        lo, hi = _INT_RANGES[base]
        return ((lambda v: isinstance(v, int) and lo <= v < hi),
                f"of type 'int' and an integer in [{lo}, {hi - 1}]")
    top = _FLOAT_MAX[base]
    # Written so that NaN passes, as in rclpy (a NaN compares false either way).
    return ((lambda v: isinstance(v, float) and (not (v < -top or v > top) or math.isinf(v))),
            f"of type 'float' and each float in [{-top:.6e}, {top:.6e}]")


def _is_sequence(value) -> bool:
    return (isinstance(value, (Sequence, Set, UserList))
            and not isinstance(value, (str, UserString)))


class FieldCodec:
    """Default, setter check and DDS conversions of one field."""

    numpy_dtype = None   # set for fields held as numpy arrays (compared with array_equal)

    def __init__(self, name: str, t: Type, default, resolve):
        self.name = name
        self.slot = '_' + name
        self.type = t
        self.ros_type = t.ros_name()
        self._given_default = default

    # Subclasses define: default(), convert(value, check) -> stored value, dds_type,
    # to_dds(value), from_dds(value). With check false (rclpy's check_fields=False) a value
    # is converted as usual but not checked.

    def _fail(self, what: str):
        raise AssertionError(f"The '{self.name}' field must be {what}")


class ScalarCodec(FieldCodec):
    def __init__(self, name, t, default, resolve):
        super().__init__(name, t, default, resolve)
        self._ok, self._what = element_check(t, resolve)
        if t.is_nested:
            cls = resolve(t.base)
            self._new = cls
            self.dds_type = cls._dds_type
            self.to_dds = lambda v: v._to_dds()
            self.from_dds = cls._from_dds
        else:
            zero = {'bool': False, 'octet': b'\x00', 'string': ''}.get(
                t.base, 0.0 if t.base.startswith('float') else 0)
            value = zero if default is None else default
            self._new = lambda: value
            self.dds_type = (dds.bounded_str[t.string_bound] if t.string_bound is not None
                             else _DDS_SCALARS[t.base])
            if t.base == 'octet':
                self.to_dds = lambda v: v[0]
                self.from_dds = lambda v: bytes((v,))
            else:
                self.to_dds = self.from_dds = None   # the same value on both sides

    def default(self):
        return self._new()

    def convert(self, value, check=True):
        if check and not self._ok(value):
            self._fail(self._what)
        return value


class NumericSequenceCodec(FieldCodec):
    """int/float sequences, held as array.array like rclpy; uint8[] goes as bytes to DDS."""

    def __init__(self, name, t, default, resolve):
        super().__init__(name, t, default, resolve)
        self.code = _TYPECODES[t.base]
        self._ok, self._what = element_check(t.element(), resolve)
        self._dtype = numpy.dtype(self.code)
        bound = t.size if t.array == 'bounded' else None
        self._bound = bound
        if t.base == 'uint8' and bound is None:
            # A `bytes` member; cyclonedds copies any buffer into the sample, so the array
            # itself is handed over, without an intermediate copy.
            self.dds_type = bytes
            self.to_dds = None
        else:
            elem = _DDS_SCALARS[t.base]
            self.dds_type = dds.sequence[elem, bound] if bound else dds.sequence[elem]
            self.to_dds = array.array.tolist
        code = self.code
        self.from_dds = lambda v: array.array(code, v)

    def default(self):
        return array.array(self.code, self._given_default or [])

    def convert(self, value, check=True):
        if isinstance(value, array.array):
            if value.typecode != self.code:
                raise AssertionError(
                    f"The '{self.name}' array.array() must have the type code of '{self.code}'")
            result = value
        elif isinstance(value, (bytes, bytearray, memoryview)) and self.code == 'B':
            result = array.array('B')
            result.frombytes(value)
        elif isinstance(value, numpy.ndarray):
            result = self._from_numpy(value)
        else:
            if check and not (_is_sequence(value) and all(self._ok(v) for v in value)):
                self._fail(f'a set or sequence and each value {self._what}')
            result = array.array(self.code, value)
        if check and self._bound is not None and len(result) > self._bound:
            self._fail(f'a set or sequence with length <= {self._bound}')
        return result

    def _from_numpy(self, value):
        # Any shape, copied in C order; the values must fit, as for a list.
        if value.dtype != self._dtype:
            kind_ok = value.dtype.kind in ('iu' if self.code not in 'fd' else 'f')
            if not kind_ok or (value.size and self.code not in 'fd' and (
                    value.min() < numpy.iinfo(self._dtype).min
                    or value.max() > numpy.iinfo(self._dtype).max)):
                self._fail(f'a set or sequence and each value {self._what}')
            value = value.astype(self._dtype)
        result = array.array(self.code)
        result.frombytes(numpy.ascontiguousarray(value))   # one copy, in C order
        return result


class NumericArrayCodec(FieldCodec):
    """int/float fixed-size arrays, held as numpy arrays like rclpy."""

    def __init__(self, name, t, default, resolve):
        super().__init__(name, t, default, resolve)
        self.numpy_dtype = numpy.dtype(_TYPECODES[t.base])
        self._ok, self._what = element_check(t.element(), resolve)
        self.dds_type = dds.array[_DDS_SCALARS[t.base], t.size]
        dtype = self.numpy_dtype
        if t.base == 'uint8':   # cyclonedds reads uint8 arrays back as bytes
            self.to_dds = numpy.ndarray.tobytes
            self.from_dds = lambda v: numpy.frombuffer(bytes(v), dtype).copy()
        else:
            self.to_dds = numpy.ndarray.tolist
            self.from_dds = lambda v: numpy.array(v, dtype)

    def default(self):
        if self._given_default is not None:
            return numpy.array(self._given_default, self.numpy_dtype)
        return numpy.zeros(self.type.size, self.numpy_dtype)

    def convert(self, value, check=True):
        n = self.type.size
        if isinstance(value, (bytes, bytearray)) and self.numpy_dtype == numpy.uint8:
            value = numpy.frombuffer(value, numpy.uint8).copy()   # e.g. a 16-byte Gid
        if isinstance(value, numpy.ndarray):
            if value.dtype != self.numpy_dtype:
                raise AssertionError(f"The '{self.name}' numpy.ndarray() must have the dtype "
                                     f"of 'numpy.{self.numpy_dtype.name}'")
            if value.size != n:
                raise AssertionError(
                    f"The '{self.name}' numpy.ndarray() must have a size of {n}")
            return value
        if check and not (
                _is_sequence(value) and len(value) == n and all(self._ok(v) for v in value)):
            self._fail(f'a set or sequence with length {n} and each value {self._what}')
        return numpy.array(value, self.numpy_dtype)


class ListCodec(FieldCodec):
    """Sequences and arrays of strings, messages, bools and bytes: plain lists in rclpy."""

    def __init__(self, name, t, default, resolve):
        super().__init__(name, t, default, resolve)
        elem_type = t.element()
        self._elem = ScalarCodec(name, elem_type, None, resolve)
        self._ok, self._what = element_check(elem_type, resolve)
        elem_dds = self._elem.dds_type
        if t.array == 'fixed':
            self.dds_type = dds.array[elem_dds, t.size]
        elif t.array == 'bounded':
            self.dds_type = dds.sequence[elem_dds, t.size]
        else:
            self.dds_type = dds.sequence[elem_dds]
        to_elem, from_elem = self._elem.to_dds, self._elem.from_dds
        self.to_dds = (lambda v: [to_elem(e) for e in v]) if to_elem else list
        self.from_dds = (lambda v: [from_elem(e) for e in v]) if from_elem else list

    def default(self):
        if self._given_default is not None:
            return list(self._given_default)
        if self.type.array == 'fixed':
            return [self._elem.default() for _ in range(self.type.size)]
        return []

    def convert(self, value, check=True):
        t = self.type
        if not check:
            return value
        if not (_is_sequence(value) and all(self._ok(v) for v in value)):
            self._fail(f'a set or sequence and each value {self._what}')
        if t.array == 'fixed' and len(value) != t.size:
            self._fail(f'a set or sequence with length {t.size}')
        if t.array == 'bounded' and len(value) > t.size:
            self._fail(f'a set or sequence with length <= {t.size}')
        return value


def make_codec(name: str, t: Type, default, resolve) -> FieldCodec:
    """resolve('pkg/msg/Name') -> the message class of a nested type."""
    if t.base == 'wstring':
        raise NotImplementedError('wstring fields are not supported by the underlay')
    if not t.array:
        return ScalarCodec(name, t, default, resolve)
    if t.base in _TYPECODES:
        if t.array == 'fixed':
            return NumericArrayCodec(name, t, default, resolve)
        return NumericSequenceCodec(name, t, default, resolve)
    return ListCodec(name, t, default, resolve)
