"""rclpy.duration.Duration: a signed span of time in integer nanoseconds."""

_S_TO_NS = 1000 * 1000 * 1000


class Duration:

    __slots__ = ('_nanoseconds',)

    def __init__(self, *, seconds=0, nanoseconds=0):
        total = int(seconds * _S_TO_NS) + int(nanoseconds)
        if not (-2**63 <= total < 2**63):
            raise OverflowError('Total nanoseconds value is too large to store in C duration_t')
        self._nanoseconds = total

    @property
    def nanoseconds(self):
        return self._nanoseconds

    def __repr__(self):
        return f'Duration(nanoseconds={self._nanoseconds})'

    def __str__(self):
        if self._nanoseconds == 0x7FFFFFFFFFFFFFFF:
            return 'Infinite'
        return f'{self._nanoseconds} nanoseconds'

    def __eq__(self, other):
        if isinstance(other, Duration):
            return self._nanoseconds == other._nanoseconds
        return NotImplemented

    def __lt__(self, other):
        if isinstance(other, Duration):
            return self._nanoseconds < other._nanoseconds
        return NotImplemented

    def __le__(self, other):
        if isinstance(other, Duration):
            return self._nanoseconds <= other._nanoseconds
        return NotImplemented

    def __gt__(self, other):
        if isinstance(other, Duration):
            return self._nanoseconds > other._nanoseconds
        return NotImplemented

    def __ge__(self, other):
        if isinstance(other, Duration):
            return self._nanoseconds >= other._nanoseconds
        return NotImplemented

    def __hash__(self):
        return hash(self._nanoseconds)

    def __add__(self, other):
        if isinstance(other, Duration):
            return Duration(nanoseconds=self._nanoseconds + other._nanoseconds)
        return NotImplemented

    def __sub__(self, other):
        if isinstance(other, Duration):
            return Duration(nanoseconds=self._nanoseconds - other._nanoseconds)
        return NotImplemented

    def __mul__(self, factor):
        if isinstance(factor, (int, float)):
            return Duration(nanoseconds=int(self._nanoseconds * factor))
        return NotImplemented

    __rmul__ = __mul__

    def to_msg(self):
        from builtin_interfaces.msg import Duration as DurationMsg
        sec, nanosec = divmod(self._nanoseconds, _S_TO_NS)
        return DurationMsg(sec=sec, nanosec=nanosec)

    @classmethod
    def from_msg(cls, msg):
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec)

    def get_c_duration(self):
        return self


Infinite = Duration(nanoseconds=0x7FFFFFFFFFFFFFFF)
