"""The main() of every node, as in ros2/demos (jazzy), plus three rules of the graph: a bad
parameter (the node's constructor raises ValueError) is one line on stderr and exit code 2,
not a traceback; a callback that raced a Ctrl-C or SIGTERM (a publish on the context the
signal has just shut down) is part of a normal stop, exit code 0; and so is a Ctrl-C whose
KeyboardInterrupt would land after the spin has ended (below)."""
import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions, get_current_signal_handlers_options


class _CtrlC:
    """Python's SIGINT handler while a node runs: KeyboardInterrupt only before the spin.

    Jazzy's rclpy installs its own SIGINT handler at init, which shuts the context down from
    another thread and then calls the handler it found, Python's, which raises
    KeyboardInterrupt in the main thread. When the spin ends on the shutdown first, that
    exception lands later, wherever the main thread is then: in destroy_node, say
    (ros-tooling/topic_tools#104), and the process dies with a traceback. Once the node
    spins, the shutdown alone stops it, as in rclcpp, so this handler raises nothing then."""

    def __init__(self):
        self.spinning = False

    def __call__(self, signum, frame):
        if not self.spinning:
            raise KeyboardInterrupt


def _install_ctrl_c():
    """Put _CtrlC under rclpy's handler; None where that cannot be done without removing it."""
    if get_current_signal_handlers_options() != SignalHandlerOptions.NO or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        return None     # rclpy's handler is in already (a second run in one process, a test)
    ctrl_c = _CtrlC()
    signal.signal(signal.SIGINT, ctrl_c)
    return ctrl_c


def run(node_class, args=None, error_prefix=''):
    """Spins one node_class() until Ctrl-C or shutdown; returns the exit code."""
    ctrl_c = _install_ctrl_c()
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = node_class()
        except ValueError as e:
            print(f'{error_prefix}{e}', file=sys.stderr)
            return 2
        if ctrl_c is not None:
            ctrl_c.spinning = True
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
