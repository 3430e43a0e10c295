"""rclpy.clock: Clock, ROSClock (system time unless use_sim_time) and the ClockType enum."""
import threading
import time as _time

from rclpy.clock_type import ClockType
from rclpy.duration import Duration
from rclpy.time import Time

__all__ = ['Clock', 'ClockType', 'ROSClock']


class Clock:

    def __init__(self, *, clock_type=ClockType.SYSTEM_TIME):
        if not isinstance(clock_type, ClockType):
            raise TypeError('Clock type must be a ClockType enum')
        if clock_type == ClockType.UNINITIALIZED:
            raise ValueError('Clock type UNINITIALIZED is not supported')
        self._clock_type = clock_type

    @property
    def clock_type(self):
        return self._clock_type

    def __repr__(self):
        return f'Clock(clock_type={self._clock_type.name})'

    def now(self):
        if self._clock_type == ClockType.STEADY_TIME:
            ns = _time.monotonic_ns()
        else:
            ns = _time.time_ns()
        return Time(nanoseconds=ns, clock_type=self._clock_type)

    def sleep_for(self, rel_time, context=None):
        if isinstance(rel_time, (int, float)):
            rel_time = Duration(seconds=rel_time)
        return self.sleep_until(self.now() + rel_time, context)

    def sleep_until(self, until, context=None):
        """Sleep until a time on this clock; returns False if the context shut down first."""
        from rclpy.utilities import get_default_context
        context = context or get_default_context()
        if until.clock_type != self._clock_type:
            raise ValueError("Until's clock type does not match this clock's type")
        woken = threading.Event()
        context.on_shutdown(woken.set)
        while context.ok():
            remaining = (until - self.now()).nanoseconds
            if remaining <= 0:
                return True
            woken.wait(remaining / 1e9)
        return False


class ROSClock(Clock):

    def __init__(self):
        super().__init__(clock_type=ClockType.ROS_TIME)

    @property
    def ros_time_is_active(self):
        return False
