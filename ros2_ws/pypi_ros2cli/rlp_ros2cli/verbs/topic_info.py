"""`ros2 topic info TOPIC [-v]`: type, publisher and subscription counts (and each endpoint)."""
from ..cli_node import CliNode, add_spin_time_argument
from ..message_types import expand_topic_name, topic_types


def add_arguments(parser):
    add_spin_time_argument(parser)
    parser.add_argument('topic_name', help="Name of the ROS topic to get info (e.g. '/chatter')")
    parser.add_argument('--verbose', '-v', action='store_true',
                        help='Prints detailed information like node name, node namespace, topic '
                             'type, topic type hash, GUID, and QoS Profile of the publishers and '
                             'subscribers to this topic')


def main(args):
    topic = expand_topic_name(args.topic_name)
    with CliNode(args) as node:
        types = topic_types(node, topic)
        if types is None:
            return f"Unknown topic '{topic}'"
        end = '\n\n' if args.verbose else '\n'
        print('Type: %s' % (types[0] if len(types) == 1 else types), end=end)
        print('Publisher count: %d' % node.count_publishers(topic), end=end)
        if args.verbose:
            for info in node.get_publishers_info_by_topic(topic):
                print(info, end=end)
        print('Subscription count: %d' % node.count_subscribers(topic), end=end)
        if args.verbose:
            for info in node.get_subscriptions_info_by_topic(topic):
                print(info, end=end)
    return 0
