"""rclpy.parameter.Parameter: a named, typed value of a node."""
import array
from enum import Enum


class Parameter:

    class Type(Enum):
        NOT_SET = 0
        BOOL = 1
        INTEGER = 2
        DOUBLE = 3
        STRING = 4
        BYTE_ARRAY = 5
        BOOL_ARRAY = 6
        INTEGER_ARRAY = 7
        DOUBLE_ARRAY = 8
        STRING_ARRAY = 9

        @classmethod
        def from_parameter_value(cls, value):
            """The parameter type of a Python value; TypeError if it has none."""
            if value is None:
                return cls.NOT_SET
            if isinstance(value, bool):
                return cls.BOOL
            if isinstance(value, int):
                return cls.INTEGER
            if isinstance(value, float):
                return cls.DOUBLE
            if isinstance(value, str):
                return cls.STRING
            if isinstance(value, (list, tuple, array.array)) or _is_ndarray(value):
                items = list(value)
                if not items:
                    raise TypeError('cannot infer the type of an empty list: '
                                    'declare the parameter with a type')
                if all(isinstance(v, bytes) for v in items):
                    return cls.BYTE_ARRAY
                if all(isinstance(v, bool) for v in items):
                    return cls.BOOL_ARRAY
                if all(isinstance(v, int) and not isinstance(v, bool) for v in items):
                    return cls.INTEGER_ARRAY
                if all(isinstance(v, float) for v in items):
                    return cls.DOUBLE_ARRAY
                if all(isinstance(v, str) for v in items):
                    return cls.STRING_ARRAY
                raise TypeError(f'The given value is not a list of one of the allowed types '
                                f"'{value}'.")
            raise TypeError(f"The given value is not one of the allowed types '{value}'.")

        def check(self, parameter_value):
            try:
                return Parameter.Type.from_parameter_value(parameter_value) == self
            except TypeError:
                return False

    def __init__(self, name, type_=None, value=None):
        if type_ is None:
            type_ = Parameter.Type.from_parameter_value(value)
        elif not isinstance(type_, Parameter.Type):
            raise TypeError("type must be an instance of '{}'".format(repr(Parameter.Type)))
        if value is not None and not type_.check(value):
            raise ValueError(f"Type '{type_}' and value '{value}' do not agree")
        if isinstance(value, tuple) or _is_ndarray(value) or isinstance(value, array.array):
            value = list(value)
        self._type_ = type_
        self._name = name
        self._value = value

    @property
    def name(self):
        return self._name

    @property
    def type_(self):
        return self._type_

    @property
    def value(self):
        return self._value

    def __repr__(self):
        return f'Parameter(name={self._name!r}, type_={self._type_}, value={self._value!r})'

    def __eq__(self, other):
        if not isinstance(other, Parameter):
            return NotImplemented
        return (self._name, self._type_, self._value) == (other._name, other._type_, other._value)

    def get_parameter_value(self):
        from rcl_interfaces.msg import ParameterValue
        pv = ParameterValue(type=self._type_.value)
        field = _VALUE_FIELDS.get(self._type_)
        if field:
            setattr(pv, field, self._value)
        return pv

    def to_parameter_msg(self):
        from rcl_interfaces.msg import Parameter as ParameterMsg
        return ParameterMsg(name=self._name, value=self.get_parameter_value())

    @classmethod
    def from_parameter_msg(cls, param_msg):
        value = parameter_value_to_python(param_msg.value)
        return cls(param_msg.name, Parameter.Type(param_msg.value.type), value)


def _is_ndarray(value):
    return type(value).__name__ == 'ndarray'



_VALUE_FIELDS = {
    Parameter.Type.BOOL: 'bool_value', Parameter.Type.INTEGER: 'integer_value',
    Parameter.Type.DOUBLE: 'double_value', Parameter.Type.STRING: 'string_value',
    Parameter.Type.BYTE_ARRAY: 'byte_array_value', Parameter.Type.BOOL_ARRAY: 'bool_array_value',
    Parameter.Type.INTEGER_ARRAY: 'integer_array_value',
    Parameter.Type.DOUBLE_ARRAY: 'double_array_value',
    Parameter.Type.STRING_ARRAY: 'string_array_value',
}


def parameter_value_to_python(parameter_value):
    """The Python value held by an rcl_interfaces/ParameterValue (None when NOT_SET)."""
    field = _VALUE_FIELDS.get(Parameter.Type(parameter_value.type))
    if field is None:
        return None
    value = getattr(parameter_value, field)
    if Parameter.Type(parameter_value.type).name.endswith('_ARRAY'):
        value = list(value)
    return value
