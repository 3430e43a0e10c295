"""`ros2 param list [NODE]`, `ros2 param get NODE NAME`, `ros2 param set NODE NAME VALUE`,
through the parameter services every node offers (rcl_interfaces/srv/*Parameters)."""
import rclpy
import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

from ..cli_node import CliNode, add_spin_time_argument
from ..message_types import expand_topic_name

SERVICE_TIMEOUT_S = 5.0

_TYPE_WORDS = {
    ParameterType.PARAMETER_BOOL: ('Boolean', 'bool_value'),
    ParameterType.PARAMETER_INTEGER: ('Integer', 'integer_value'),
    ParameterType.PARAMETER_DOUBLE: ('Double', 'double_value'),
    ParameterType.PARAMETER_STRING: ('String', 'string_value'),
    ParameterType.PARAMETER_BYTE_ARRAY: ('Byte values', 'byte_array_value'),
    ParameterType.PARAMETER_BOOL_ARRAY: ('Boolean values', 'bool_array_value'),
    ParameterType.PARAMETER_INTEGER_ARRAY: ('Integer values', 'integer_array_value'),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ('Double values', 'double_array_value'),
    ParameterType.PARAMETER_STRING_ARRAY: ('String values', 'string_array_value'),
}


def _call(node, srv_type, node_name, service, request):
    client = node.create_client(srv_type, f'{expand_topic_name(node_name)}/{service}')
    if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
        raise RuntimeError(f'Node not found: {expand_topic_name(node_name)}')
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=SERVICE_TIMEOUT_S)
    if not future.done():
        raise RuntimeError(f'Timed out waiting for {service} of {node_name}')
    return future.result()


def value_from_text(text):
    """A command-line value as a ParameterValue, read as YAML like ROS 2 does."""
    value = yaml.safe_load(text) if text.strip() else ''
    pv = ParameterValue()
    if isinstance(value, bool):
        pv.type, pv.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        pv.type, pv.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        pv.type, pv.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, list) and value and all(isinstance(v, bool) for v in value):
        pv.type, pv.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, value
    elif isinstance(value, list) and value and all(isinstance(v, int) for v in value):
        pv.type, pv.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, value
    elif isinstance(value, list) and value and all(isinstance(v, (int, float)) for v in value):
        pv.type = ParameterType.PARAMETER_DOUBLE_ARRAY
        pv.double_array_value = [float(v) for v in value]
    elif isinstance(value, list) and all(isinstance(v, str) for v in value):
        pv.type, pv.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, value
    else:
        pv.type, pv.string_value = ParameterType.PARAMETER_STRING, text
    return pv


class List:

    @staticmethod
    def add_arguments(parser):
        add_spin_time_argument(parser)
        parser.add_argument('node_name', nargs='?', help='Name of the ROS node')

    @staticmethod
    def main(args):
        with CliNode(args) as node:
            if args.node_name:
                targets = [expand_topic_name(args.node_name)]
            else:
                targets = [n for n in node.get_fully_qualified_node_names()
                           if not n.split('/')[-1].startswith('_')]
            for target in sorted(targets):
                result = _call(node, ListParameters, target, 'list_parameters',
                               ListParameters.Request())
                if not args.node_name:
                    print(f'{target}:')
                for name in sorted(result.result.names):
                    print(f'  {name}')
        return 0


class Get:

    @staticmethod
    def add_arguments(parser):
        add_spin_time_argument(parser)
        parser.add_argument('node_name', help='Name of the ROS node')
        parser.add_argument('parameter_name', help='Name of the parameter')

    @staticmethod
    def main(args):
        with CliNode(args, spin_time=0.0) as node:
            response = _call(node, GetParameters, args.node_name, 'get_parameters',
                             GetParameters.Request(names=[args.parameter_name]))
        if not response.values:
            return 'Parameter not set'
        value = response.values[0]
        if value.type == ParameterType.PARAMETER_NOT_SET:
            return 'Parameter not set'
        word, field = _TYPE_WORDS[value.type]
        shown = getattr(value, field)
        print(f'{word} value is: {list(shown) if word.endswith("values") else shown}')
        return 0


class Set:

    @staticmethod
    def add_arguments(parser):
        add_spin_time_argument(parser)
        parser.add_argument('node_name', help='Name of the ROS node')
        parser.add_argument('parameter_name', help='Name of the parameter')
        parser.add_argument('value', help='Value of the parameter')

    @staticmethod
    def main(args):
        parameter = ParameterMsg(name=args.parameter_name, value=value_from_text(args.value))
        with CliNode(args, spin_time=0.0) as node:
            response = _call(node, SetParameters, args.node_name, 'set_parameters',
                             SetParameters.Request(parameters=[parameter]))
        result = response.results[0]
        if result.successful:
            print('Set parameter successful' + (f': {result.reason}' if result.reason else ''))
            return 0
        return 'Setting parameter failed' + (f': {result.reason}' if result.reason else '')
