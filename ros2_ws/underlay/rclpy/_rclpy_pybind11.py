"""Stand-ins for the error types of rclpy's C extension, under the same import path."""


class RCLError(RuntimeError):
    pass


class RCLInvalidROSArgsError(RCLError):
    pass


class UnknownROSArgsError(RCLError):
    pass


class InvalidHandle(RuntimeError):
    pass
