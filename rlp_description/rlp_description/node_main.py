"""The main() of every node, as in ros2/demos (jazzy), plus the rules of the graph for how a node
ends:

- a bad parameter (the node's constructor raises ValueError) is one line on stderr and exit
  code 2, not a traceback;
- a callback that raced a Ctrl-C or SIGTERM (a publish on the context the signal has just shut
  down) is part of a normal stop, exit code 0;
- the stop is noticed however the context went down. Jazzy's signal thread triggers the
  executors' guard conditions *before* it shuts the contexts down, so a wait woken by the
  trigger can see a context still up, sleep again, and never hear of the shutdown (a node with
  no timer then sleeps on until another signal wakes it). The executor therefore never sleeps
  longer than SHUTDOWN_POLL_S;
- a Ctrl-C whose KeyboardInterrupt lands after the spin has ended (in destroy_node, say:
  ros-tooling/topic_tools#104) is a stop request that is already being carried out, not a crash.
"""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

# The longest the executor waits before it looks at the context again.
SHUTDOWN_POLL_S = 0.5


def run(node_class, args=None, error_prefix=''):
    """Spins one node_class() until Ctrl-C or shutdown; returns the exit code."""
    rclpy.init(args=args)
    node = None
    executor = None
    try:
        try:
            node = node_class()
        except ValueError as e:
            print(f'{error_prefix}{e}', file=sys.stderr)
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while executor.context.ok():
            executor.spin_once(timeout_sec=SHUTDOWN_POLL_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():                      # a real error: the context is still up
            raise
    finally:
        _clean_up(node, executor)
    return 0


def _clean_up(node, executor):
    """Destroys what run() made. A KeyboardInterrupt here only cuts the clean-up short: the
    process is stopping anyway, and the kernel frees what is left."""
    try:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    except KeyboardInterrupt:
        pass
