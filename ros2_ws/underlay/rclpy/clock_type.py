from enum import IntEnum


class ClockType(IntEnum):
    """The three clocks of ROS 2."""

    UNINITIALIZED = 0
    ROS_TIME = 1
    SYSTEM_TIME = 2
    STEADY_TIME = 3
