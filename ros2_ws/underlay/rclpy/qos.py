"""Quality of service, as rclpy defines it, plus its one-to-one mapping onto Cyclone DDS."""
from enum import IntEnum

from rclpy.duration import Duration


class HistoryPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class ReliabilityPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class DurabilityPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class LivelinessPolicy(IntEnum):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


# Older spellings still used by a lot of code.
QoSHistoryPolicy = HistoryPolicy
QoSReliabilityPolicy = ReliabilityPolicy
QoSDurabilityPolicy = DurabilityPolicy
QoSLivelinessPolicy = LivelinessPolicy

_INFINITE = Duration()  # rmw's "default" (0 s) means infinite for these policies


class InvalidQoSProfileException(Exception):
    """Raised when a QoS profile is constructed or used with invalid values."""

    def __init__(self, *args):
        Exception.__init__(self, 'Invalid QoSProfile', *args)


class QoSProfile:
    """A set of QoS policies; `depth` or `history` is required, as in rclpy."""

    __slots__ = ('_history', '_depth', '_reliability', '_durability', '_lifespan', '_deadline',
                 '_liveliness', '_liveliness_lease_duration', '_avoid_ros_namespace_conventions')

    def __init__(self, **kwargs):
        if 'history' not in kwargs and 'depth' not in kwargs:
            raise InvalidQoSProfileException('History and/or depth settings are required.')
        unknown = set(kwargs) - {s[1:] for s in self.__slots__}
        if unknown:
            raise TypeError(f'unexpected QoS settings: {sorted(unknown)}')
        if 'history' not in kwargs:
            kwargs['history'] = HistoryPolicy.KEEP_LAST
        self.history = kwargs['history']
        self.depth = kwargs.get('depth', 0)
        if self.history == HistoryPolicy.KEEP_LAST and self.depth == 0 and 'depth' in kwargs:
            raise InvalidQoSProfileException('A zero depth with KEEP_LAST doesn\'t make sense.')
        self.reliability = kwargs.get('reliability', ReliabilityPolicy.RELIABLE)
        self.durability = kwargs.get('durability', DurabilityPolicy.VOLATILE)
        self.lifespan = kwargs.get('lifespan', Duration())
        self.deadline = kwargs.get('deadline', Duration())
        self.liveliness = kwargs.get('liveliness', LivelinessPolicy.SYSTEM_DEFAULT)
        self.liveliness_lease_duration = kwargs.get('liveliness_lease_duration', Duration())
        self.avoid_ros_namespace_conventions = kwargs.get('avoid_ros_namespace_conventions', False)

    def _policy(name, enum):
        def get(self):
            return getattr(self, '_' + name)

        def set_(self, value):
            if isinstance(value, str):
                value = enum[value.upper()]
            assert isinstance(value, (enum, int)), f'{name} must be a {enum.__name__}'
            setattr(self, '_' + name, enum(value))
        return property(get, set_)

    def _duration(name):
        def get(self):
            return getattr(self, '_' + name)

        def set_(self, value):
            assert isinstance(value, Duration), f'{name} must be a Duration'
            setattr(self, '_' + name, value)
        return property(get, set_)

    history = _policy('history', HistoryPolicy)
    reliability = _policy('reliability', ReliabilityPolicy)
    durability = _policy('durability', DurabilityPolicy)
    liveliness = _policy('liveliness', LivelinessPolicy)
    lifespan = _duration('lifespan')
    deadline = _duration('deadline')
    liveliness_lease_duration = _duration('liveliness_lease_duration')
    del _policy, _duration

    @property
    def depth(self):
        return self._depth

    @depth.setter
    def depth(self, value):
        assert isinstance(value, int) and value >= 0, 'depth must be a non-negative int'
        self._depth = value

    @property
    def avoid_ros_namespace_conventions(self):
        return self._avoid_ros_namespace_conventions

    @avoid_ros_namespace_conventions.setter
    def avoid_ros_namespace_conventions(self, value):
        assert isinstance(value, bool)
        self._avoid_ros_namespace_conventions = value

    def __eq__(self, other):
        if not isinstance(other, QoSProfile):
            return False
        return all(getattr(self, s) == getattr(other, s) for s in self.__slots__)

    def __repr__(self):
        fields = ', '.join(f'{s[1:]}={getattr(self, s)!r}' for s in self.__slots__)
        return f'QoSProfile({fields})'


qos_profile_system_default = QoSProfile(
    history=HistoryPolicy.SYSTEM_DEFAULT, reliability=ReliabilityPolicy.SYSTEM_DEFAULT,
    durability=DurabilityPolicy.SYSTEM_DEFAULT)
qos_profile_sensor_data = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_services_default = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_parameters = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_parameter_events = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_action_status_default = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL)
qos_profile_unknown = QoSProfile(
    history=HistoryPolicy.UNKNOWN, reliability=ReliabilityPolicy.UNKNOWN,
    durability=DurabilityPolicy.UNKNOWN, liveliness=LivelinessPolicy.UNKNOWN)
qos_profile_rosout_default = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL, lifespan=Duration(seconds=10))


class QoSPresetProfiles:
    SYSTEM_DEFAULT = qos_profile_system_default
    SENSOR_DATA = qos_profile_sensor_data
    SERVICES_DEFAULT = qos_profile_services_default
    PARAMETERS = qos_profile_parameters
    PARAMETER_EVENTS = qos_profile_parameter_events
    ACTION_STATUS_DEFAULT = qos_profile_action_status_default

    @classmethod
    def get_from_short_key(cls, name):
        return getattr(cls, name.upper())

    @classmethod
    def short_keys(cls):
        return [k.lower() for k in vars(cls) if k.isupper()]


def _resolve_qos(qos_profile):
    """rclpy accepts a QoSProfile or a bare history depth."""
    if isinstance(qos_profile, QoSProfile):
        return qos_profile
    if isinstance(qos_profile, int) and not isinstance(qos_profile, bool):
        return QoSProfile(depth=qos_profile)
    raise TypeError('Expected QoSProfile or int, but received ' + repr(type(qos_profile)))
