"""`ros2 service list [-t] [-c]` and `ros2 service call NAME TYPE [YAML] [-r RATE]`."""
import importlib
import time

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException

from ..cli_node import CliNode, add_spin_time_argument, is_hidden_name
from ..message_types import expand_topic_name
from ..message_yaml import set_message_fields


class List:

    @staticmethod
    def add_arguments(parser):
        add_spin_time_argument(parser)
        parser.add_argument('-t', '--show-types', action='store_true',
                            help='Additionally show the service type')
        parser.add_argument('-c', '--count-services', action='store_true',
                            help='Only display the number of services discovered')
        parser.add_argument('--include-hidden-services', action='store_true',
                            help='Consider hidden services as well')

    @staticmethod
    def main(args):
        with CliNode(args) as node:
            services = [(n, t) for n, t in sorted(node.get_service_names_and_types())
                        if args.include_hidden_services or not is_hidden_name(n)]
        if args.count_services:
            print(len(services))
            return 0
        for name, types in services:
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
        return 0


def service_class(service_type):
    """The class of 'pkg/srv/Type' (or 'pkg/Type'), as ROS 2's requester imports it."""
    parts = service_type.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'srv', parts[1]]
    try:
        if len(parts) != 3 or not all(parts):
            raise ValueError(service_type)
        srv = getattr(importlib.import_module('.'.join(parts[:-1])), parts[-1])
    except (AttributeError, ModuleNotFoundError, ValueError):
        raise RuntimeError('The passed service type is invalid')
    if not (hasattr(srv, 'Request') and hasattr(srv, 'Response')):
        raise RuntimeError('The passed type is not a service')
    return srv, parts[0], parts[-1]


class Call:

    @staticmethod
    def add_arguments(parser):
        parser.add_argument('service_name',
                            help="Name of the ROS service to call to (e.g. '/add_two_ints')")
        parser.add_argument('service_type',
                            help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
        parser.add_argument('values', nargs='?', default='{}',
                            help='Values to fill the service request with in YAML format (e.g. '
                                 '"{a: 1, b: 2}"), otherwise the service request will be '
                                 'published with default values')
        parser.add_argument('-r', '--rate', metavar='N', type=float,
                            help='Repeat the call at a specific rate in Hz')

    @staticmethod
    def main(args):
        if args.rate is not None and args.rate <= 0:
            raise RuntimeError('rate must be greater than zero')
        period = 1.0 / args.rate if args.rate else None
        srv, package, name = service_class(args.service_type)
        values = yaml.safe_load(args.values)
        request = srv.Request()
        try:
            set_message_fields(request, values or {})
        except Exception as e:
            return f'Failed to populate field: {e}'
        try:
            with CliNode(node_name=f'_ros2cli_requester_{package}_{name}', spin_time=0.0) \
                    as node:
                return _call(node, srv, expand_topic_name(args.service_name), request, period)
        except (KeyboardInterrupt, ExternalShutdownException):
            return 0


def _call(node, srv, service_name, request, period):
    client = node.create_client(srv, service_name)
    if not client.service_is_ready():
        print('waiting for service to become available...', flush=True)
        client.wait_for_service()
    while True:
        print('requester: making request: %r\n' % request, flush=True)
        last_call = time.time()
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future)
        if future.result() is None:
            raise RuntimeError('Exception while calling service: %r' % future.exception())
        print('response:\n%r\n' % future.result(), flush=True)
        if period is None or not rclpy.ok():
            return 0
        wait = last_call + period - time.time()
        if wait > 0:
            time.sleep(wait)
