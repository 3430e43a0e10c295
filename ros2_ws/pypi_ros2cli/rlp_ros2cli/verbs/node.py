"""`ros2 node list [-a] [-c]`: nodes learnt from the graph (ros_discovery_info)."""
import sys

from ..cli_node import CliNode, add_spin_time_argument, is_hidden_name


def add_arguments(parser):
    add_spin_time_argument(parser)
    parser.add_argument('-a', '--all', action='store_true',
                        help='Display all nodes even hidden ones')
    parser.add_argument('-c', '--count-nodes', action='store_true',
                        help='Only display the number of nodes discovered')


def full_name(name, namespace):
    return namespace.rstrip('/') + '/' + name


def main(args):
    with CliNode(args) as node:
        names = sorted(full_name(name, ns) for name, ns in node.get_node_names_and_namespaces()
                       if args.all or not is_hidden_name(name))
    if args.count_nodes:
        print(len(names))
        return 0
    if len(set(names)) != len(names):
        print('WARNING: Be aware that there are nodes in the graph that share an exact name, '
              'which can have unintended side effects.', file=sys.stderr)
    for name in names:
        print(name)
    return 0
