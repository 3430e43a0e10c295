"""The main() of every node, as in ros2/demos (jazzy), plus two rules of the graph: a bad
parameter (the node's constructor raises ValueError) is one line on stderr and exit code 2,
not a traceback; and a callback that raced a Ctrl-C or SIGTERM (a publish on the context the
signal has just shut down) is part of a normal stop, exit code 0."""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException


def run(node_class, args=None, error_prefix=''):
    """Spins one node_class() until Ctrl-C or shutdown; returns the exit code."""
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = node_class()
        except ValueError as e:
            print(f'{error_prefix}{e}', file=sys.stderr)
            return 2
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():                      # a real error: the context is still up
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
