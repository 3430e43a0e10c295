"""The --qos-* options of `ros2 topic echo|pub|hz` and how ROS 2 turns them into a QoSProfile."""
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, QoSPresetProfiles, QoSProfile, ReliabilityPolicy)

_POLICY_CHOICES = {
    'history': ('system_default', 'keep_last', 'keep_all', 'unknown'),
    'reliability': ('system_default', 'reliable', 'best_effort', 'unknown'),
    'durability': ('system_default', 'transient_local', 'volatile', 'unknown'),
}
_POLICY_ENUMS = {
    'history': HistoryPolicy, 'reliability': ReliabilityPolicy, 'durability': DurabilityPolicy}


def _profile_keys():
    return ['default', *[k for k in QoSPresetProfiles.short_keys() if k != 'default']]


def add_qos_arguments(parser, entity_type, default_profile='default'):
    parser.add_argument(
        '--qos-profile', choices=_profile_keys(), default=default_profile,
        help=f'Quality of service preset profile to {entity_type} with '
             f'(default: {default_profile})')
    parser.add_argument('--qos-depth', metavar='N', type=int, default=None,
                        help=f'Queue size setting to {entity_type} with '
                             '(overrides depth value of --qos-profile option)')
    for policy, choices in _POLICY_CHOICES.items():
        parser.add_argument(
            f'--qos-{policy}', choices=choices, default=None,
            help=f'Quality of service {policy} setting to {entity_type} with '
                 f'(overrides {policy} value of --qos-profile option)')


def _preset(name):
    if name == 'default':
        return QoSProfile(depth=10)  # rclpy's default: reliable, volatile, keep last 10
    return QoSPresetProfiles.get_from_short_key(name)


def profile_from_args(args, *, reliability=None, durability=None):
    """The preset, then what the caller adapted (echo adapts to publishers), then --qos-*."""
    base = _preset(args.qos_profile)
    policies = {
        'history': base.history, 'depth': base.depth,
        'reliability': reliability if reliability is not None else base.reliability,
        'durability': durability if durability is not None else base.durability,
    }
    for policy, enum in _POLICY_ENUMS.items():
        value = getattr(args, f'qos_{policy}', None)
        if value is not None:
            policies[policy] = enum[value.upper()]
    if args.qos_depth is not None:
        policies['depth'] = args.qos_depth
    return QoSProfile(**policies)


def choose_qos(node, topic_name, args):
    """Match the publishers as ROS 2 does: RELIABLE / TRANSIENT_LOCAL only if all offer it."""
    publishers = node.get_publishers_info_by_topic(topic_name)
    if not publishers:
        return profile_from_args(args)
    reliability = durability = None
    if args.qos_reliability is None:
        reliable = sum(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                       for p in publishers)
        if reliable == len(publishers):
            reliability = ReliabilityPolicy.RELIABLE
        else:
            if reliable:
                print('Some, but not all, publishers are offering '
                      'QoSReliabilityPolicy.RELIABLE. Falling back to '
                      'QoSReliabilityPolicy.BEST_EFFORT as it will connect to all publishers')
            reliability = ReliabilityPolicy.BEST_EFFORT
    if args.qos_durability is None:
        transient = sum(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                        for p in publishers)
        if transient == len(publishers):
            durability = DurabilityPolicy.TRANSIENT_LOCAL
        else:
            if transient:
                print('Some, but not all, publishers are offering '
                      'QoSDurabilityPolicy.TRANSIENT_LOCAL. Falling back to '
                      'QoSDurabilityPolicy.VOLATILE as it will connect to all publishers')
            durability = DurabilityPolicy.VOLATILE
    return profile_from_args(args, reliability=reliability, durability=durability)
