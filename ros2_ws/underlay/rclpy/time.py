"""rclpy.time.Time: a point in time on a given clock, in integer nanoseconds."""
from rclpy.clock_type import ClockType
from rclpy.duration import Duration

_S_TO_NS = 1000 * 1000 * 1000


class Time:

    __slots__ = ('_nanoseconds', '_clock_type')

    def __init__(self, *, seconds=0, nanoseconds=0, clock_type=ClockType.SYSTEM_TIME):
        if not isinstance(clock_type, ClockType):
            raise TypeError('Clock type must be a ClockType enum')
        if seconds < 0:
            raise ValueError('Seconds value must not be negative')
        if nanoseconds < 0:
            raise ValueError('Nanoseconds value must not be negative')
        total = int(seconds * _S_TO_NS) + int(nanoseconds)
        if total >= 2**63:
            raise OverflowError('Total nanoseconds value is too large to store in C time point.')
        self._nanoseconds = total
        self._clock_type = clock_type

    @property
    def nanoseconds(self):
        return self._nanoseconds

    @property
    def clock_type(self):
        return self._clock_type

    def seconds_nanoseconds(self):
        return divmod(self._nanoseconds, _S_TO_NS)

    def __repr__(self):
        return f'Time(nanoseconds={self._nanoseconds}, clock_type={self._clock_type.name})'

    def _check(self, other):
        if not isinstance(other, Time):
            raise TypeError("Can't compare times with different types")
        if self._clock_type != other._clock_type:
            raise TypeError("Can't compare times with different clock types")

    def __add__(self, other):
        if isinstance(other, Duration):
            return Time(nanoseconds=self._nanoseconds + other.nanoseconds,
                        clock_type=self._clock_type)
        if isinstance(other, Time):
            raise TypeError('Time.__add__ requires a Duration')
        return NotImplemented

    __radd__ = __add__

    def __sub__(self, other):
        if isinstance(other, Time):
            if self._clock_type != other._clock_type:
                raise TypeError("Can't subtract times with different clock types")
            return Duration(nanoseconds=self._nanoseconds - other._nanoseconds)
        if isinstance(other, Duration):
            return Time(nanoseconds=self._nanoseconds - other.nanoseconds,
                        clock_type=self._clock_type)
        return NotImplemented

    def __eq__(self, other):
        if isinstance(other, Time):
            self._check(other)
            return self._nanoseconds == other._nanoseconds
        return NotImplemented

    def __lt__(self, other):
        self._check(other)
        return self._nanoseconds < other._nanoseconds

    def __le__(self, other):
        self._check(other)
        return self._nanoseconds <= other._nanoseconds

    def __gt__(self, other):
        self._check(other)
        return self._nanoseconds > other._nanoseconds

    def __ge__(self, other):
        self._check(other)
        return self._nanoseconds >= other._nanoseconds

    def __hash__(self):
        return hash((self._nanoseconds, self._clock_type))

    def to_msg(self):
        from builtin_interfaces.msg import Time as TimeMsg
        sec, nanosec = self.seconds_nanoseconds()
        return TimeMsg(sec=sec, nanosec=nanosec)

    @classmethod
    def from_msg(cls, msg, clock_type=ClockType.ROS_TIME):
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec, clock_type=clock_type)
