"""`ros2 topic pub TOPIC TYPE [YAML] [--once | --times N] [--rate R] [-w N]`."""
import time

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException

from ..cli_node import CliNode, add_spin_time_argument, wait_until
from ..message_types import expand_topic_name, message_class
from ..message_yaml import set_message_fields
from ..qos_args import add_qos_arguments, profile_from_args


def positive_float(text):
    value = float(text)
    if value <= 0:
        raise ValueError('must be positive')
    return value


def nonnegative_int(text):
    value = int(text)
    if value < 0:
        raise ValueError('must not be negative')
    return value


def add_arguments(parser):
    add_spin_time_argument(parser)
    add_qos_arguments(parser, 'publish', 'default')
    parser.add_argument('topic_name', help="Name of the ROS topic to publish to (e.g. '/chatter')")
    parser.add_argument('message_type', help="Type of the ROS message (e.g. 'std_msgs/String')")
    parser.add_argument('values', nargs='?', default='{}',
                        help='Values to fill the message with in YAML format (e.g. '
                             '"data: Hello World"), otherwise the message will be published '
                             'with default values')
    parser.add_argument('-r', '--rate', metavar='N', type=positive_float, default=1.0,
                        help='Publishing rate in Hz (default: 1)')
    parser.add_argument('-p', '--print', metavar='N', type=int, default=1,
                        help='Only print every N-th published message (default: 1)')
    group = parser.add_mutually_exclusive_group()
    group.add_argument('-1', '--once', action='store_true', help='Publish one message and exit')
    group.add_argument('-t', '--times', type=nonnegative_int, metavar='TIMES', default=0,
                       help='Publish this number of times and then exit')
    parser.add_argument('-w', '--wait-matching-subscriptions', type=nonnegative_int,
                        default=None, metavar='N',
                        help='Wait until finding the specified number of matching '
                             'subscriptions. Defaults to 1 when using "-1"/"--once"/"--times", '
                             'otherwise defaults to 0.')
    parser.add_argument('--keep-alive', metavar='N', type=float, default=0.1,
                        help='Keep publishing node alive for N seconds after the last msg '
                             '(default: 0.1)')
    parser.add_argument('-n', '--node-name',
                        help='Name of the created publishing node')


def main(args):
    msg_class = message_class(args.message_type)
    values = yaml.safe_load(args.values)
    if values is None:
        values = {}
    if not isinstance(values, dict):
        return 'The passed value needs to be a dictionary in YAML format'
    msg = msg_class()
    try:
        set_message_fields(msg, values)
    except Exception as e:
        return f'Failed to populate field: {e}'
    times = 1 if args.once else args.times
    wait_for = args.wait_matching_subscriptions
    if wait_for is None:
        wait_for = 1 if times else 0
    try:
        with CliNode(args, node_name=args.node_name, spin_time=0.0) as node:
            return _publish(node, msg, expand_topic_name(args.topic_name), args, times, wait_for)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0


def _publish(node, msg, topic, args, times, wait_for):
    publisher = node.create_publisher(type(msg), topic, profile_from_args(args))
    if publisher.get_subscription_count() < wait_for:
        print(f'Waiting for at least {wait_for} matching subscription(s)...', flush=True)
        while publisher.get_subscription_count() < wait_for:
            wait_until(node, lambda: publisher.get_subscription_count() >= wait_for, timeout=1.0)
            if publisher.get_subscription_count() < wait_for:
                print(f'Waiting for at least {wait_for} matching subscription(s)...',
                      flush=True)
    print('publisher: beginning loop', flush=True)
    count = 0

    def publish_once():
        nonlocal count
        count += 1
        if args.print and count % args.print == 0:
            print('publishing #%d: %r\n' % (count, msg), flush=True)
        publisher.publish(msg)

    publish_once()
    if times != 1:
        timer = node.create_timer(1.0 / args.rate, publish_once)
        while rclpy.ok() and (times == 0 or count < times):
            rclpy.spin_once(node, timeout_sec=0.1)
        node.destroy_timer(timer)
    # Give the last message time to reach the wire before the node goes away.
    time.sleep(args.keep_alive)
    return 0
