"""`ros2 topic echo TOPIC [TYPE] [--once] [--qos-*]`: print messages as YAML, `---` after each."""
import time

import rclpy
from rclpy.executors import ExternalShutdownException

from ..cli_node import CliNode, add_spin_time_argument
from ..message_types import expand_topic_name, message_class, wait_for_topic_class
from ..message_yaml import message_to_yaml
from ..qos_args import add_qos_arguments, choose_qos

DEFAULT_TRUNCATE_LENGTH = 128


def add_arguments(parser):
    add_spin_time_argument(parser)
    add_qos_arguments(parser, 'subscribe', 'sensor_data')
    parser.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    parser.add_argument('message_type', nargs='?',
                        help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    parser.add_argument('--csv', action='store_true', help='Output all recursive fields '
                        'separated by commas (e.g. for plotting)')
    parser.add_argument('--field', type=str, default=None,
                        help='Echo a selected field of a message. Use "." to select a nested '
                             'field (e.g. "header.stamp")')
    parser.add_argument('-f', '--full-length', action='store_true',
                        help='Output all elements for arrays, bytes, and string with a length '
                             '> --truncate-length, by default they are truncated after '
                             '--truncate-length elements with \'...\'')
    parser.add_argument('-l', '--truncate-length', type=int, default=DEFAULT_TRUNCATE_LENGTH,
                        help='The length to truncate arrays, bytes, and string to '
                             f'(default: {DEFAULT_TRUNCATE_LENGTH})')
    parser.add_argument('--no-arr', action='store_true',
                        help="Don't print array fields of messages")
    parser.add_argument('--no-str', action='store_true',
                        help="Don't print string fields of messages")
    parser.add_argument('--flow-style', action='store_true',
                        help='Print collections in the block style (not available with csv format)')
    parser.add_argument('--filter', dest='filter_expr', default=None,
                        help='Python expression to filter messages that are printed. Expression '
                             "can use 'm' for the message, e.g. \"m.data == 'hello'\"")
    parser.add_argument('--once', action='store_true', help='Print the first message received '
                        'and then exit')
    parser.add_argument('--timeout', type=float, default=None,
                        help='Exit with an error after this many seconds without a message')


def main(args):
    topic = expand_topic_name(args.topic_name)
    try:
        with CliNode(args) as node:
            return _echo(node, topic, args)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0


def _echo(node, topic, args):
    if args.message_type is not None:
        msg_class = message_class(args.message_type)
    else:
        msg_class = wait_for_topic_class(node, topic)
        if msg_class is None:
            return 'Could not determine the type for the passed topic'
    qos = choose_qos(node, topic, args)
    formatter = _formatter(args)
    state = {'count': 0, 'last': time.monotonic()}

    def on_message(msg):
        if args.once and state['count']:
            return
        if args.filter_expr is not None and not eval(args.filter_expr, {'m': msg}):
            return
        state['count'] += 1
        state['last'] = time.monotonic()
        value = msg
        if args.field is not None:
            for part in args.field.split('.'):
                value = getattr(value, part)
        print(formatter(value), end='', flush=True)

    node.create_subscription(msg_class, topic, on_message, qos)
    while rclpy.ok():
        rclpy.spin_once(node, timeout_sec=0.1)
        if args.once and state['count']:
            break
        if args.timeout is not None and time.monotonic() - state['last'] > args.timeout:
            return f"Timeout after {args.timeout} seconds without a message on '{topic}'"
    return 0


def _formatter(args):
    truncate = None if args.full_length else args.truncate_length
    if args.csv:
        from ..message_yaml import message_to_csv
        return lambda value: message_to_csv(
            value, truncate_length=truncate, no_arr=args.no_arr, no_str=args.no_str) + '\n'

    def to_yaml(value):
        if hasattr(value, 'get_fields_and_field_types'):
            text = message_to_yaml(value, truncate_length=truncate, no_arr=args.no_arr,
                                   no_str=args.no_str, flow_style=args.flow_style)
        else:
            import yaml
            text = yaml.safe_dump(value, default_flow_style=args.flow_style,
                                  explicit_end=False).removesuffix('...\n')
        return text + '---\n'
    return to_yaml
