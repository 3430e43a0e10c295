"""The exceptions rclpy raises, with rclpy's names."""


class NotInitializedException(Exception):
    def __init__(self, *args):
        Exception.__init__(self, 'rclpy.init() has not been called', *args)


class InvalidHandle(Exception):
    pass


class NameValidationException(Exception):
    def __init__(self, name_type, name, error_msg, invalid_index):
        super().__init__(f"Invalid {name_type}: {error_msg}:\n  '{name}'\n   "
                         + ' ' * invalid_index + '^')


class InvalidNodeNameException(NameValidationException):
    def __init__(self, *args):
        NameValidationException.__init__(self, 'node name', *args)


class InvalidNamespaceException(NameValidationException):
    def __init__(self, *args):
        NameValidationException.__init__(self, 'namespace', *args)


class InvalidTopicNameException(NameValidationException):
    def __init__(self, *args):
        NameValidationException.__init__(self, 'topic name', *args)


class InvalidServiceNameException(NameValidationException):
    def __init__(self, *args):
        NameValidationException.__init__(self, 'service name', *args)


class ParameterException(Exception):
    def __init__(self, error_msg, parameters, *args):
        Exception.__init__(self, f'{error_msg}: {parameters}', *args)


class ParameterNotDeclaredException(ParameterException):
    def __init__(self, parameters, *args):
        ParameterException.__init__(self, 'Invalid access to undeclared parameter(s)',
                                    parameters, *args)


class ParameterAlreadyDeclaredException(ParameterException):
    def __init__(self, parameters, *args):
        ParameterException.__init__(self, 'Parameter(s) already declared', parameters, *args)


class InvalidParameterException(ParameterException):
    def __init__(self, parameter, *args):
        ParameterException.__init__(self, 'Invalid parameter name', parameter, *args)


class InvalidParameterValueException(ParameterException):
    def __init__(self, parameter, value, reason, *args):
        Exception.__init__(self, f"Invalid parameter value ({value}) for parameter. "
                                 f"Reason: {reason}", parameter, *args)


class InvalidParameterTypeException(ParameterException):
    def __init__(self, desired_parameter, expected_type, *args):
        Exception.__init__(
            self,
            f"Trying to set parameter '{desired_parameter._name}' to '{desired_parameter._value}'"
            f" of type '{desired_parameter.type_.name}', expecting type '{expected_type}'",
            *args)


class ParameterImmutableException(ParameterException):
    def __init__(self, parameters, *args):
        ParameterException.__init__(self, 'Attempted to modify read-only parameter',
                                    parameters, *args)


class ParameterUninitializedException(ParameterException):
    def __init__(self, parameter_name, *args):
        Exception.__init__(self, f"The parameter '{parameter_name}' is not initialized", *args)


class ROSInterruptException(Exception):
    def __init__(self, *args):
        Exception.__init__(self, 'rclpy.shutdown() has been called', *args)
