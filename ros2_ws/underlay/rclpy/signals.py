from enum import IntEnum


class SignalHandlerOptions(IntEnum):
    """Which signals rclpy.init() installs handlers for."""

    NO = 0
    SIGINT = 1
    SIGTERM = 2
    ALL = 3
