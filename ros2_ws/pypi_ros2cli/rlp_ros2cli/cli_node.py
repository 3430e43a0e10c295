"""The node behind graph verbs (topic, node, service), like ROS 2's DirectNode without a daemon.

Discovery takes time, so a new node first spins for `spin_time` seconds; ROS 2's daemon would
already know the graph. Names starting with '_' are hidden, so this node is too.
"""
import os
import time

import rclpy

DEFAULT_SPIN_TIME = 0.5  # seconds, ROS 2's default for --spin-time


def add_spin_time_argument(parser):
    parser.add_argument(
        '--spin-time', type=float, default=DEFAULT_SPIN_TIME,
        help='Spin time in seconds to wait for discovery (only applies when not using an '
             'already running daemon)')
    parser.add_argument('-s', '--use-sim-time', action='store_true',
                        help='Enable ROS simulation time')
    parser.add_argument('--no-daemon', action='store_true',
                        help='Do not spawn nor use an already running daemon')


def is_hidden_name(name):
    """ROS 2's rule: a topic, service or node is hidden if any part of its name starts with '_'."""
    return any(part.startswith('_') for part in name.split('/'))


class CliNode:
    """`with CliNode(args) as node:` gives an rclpy node that has waited for discovery."""

    def __init__(self, args=None, *, node_name=None, spin_time=None):
        self._node_name = node_name or f'_ros2cli_{os.getpid()}'
        if spin_time is None:
            spin_time = getattr(args, 'spin_time', DEFAULT_SPIN_TIME)
        self._spin_time = spin_time
        self.node = None

    def __enter__(self):
        rclpy.init(args=[])
        self.node = rclpy.create_node(self._node_name, start_parameter_services=False)
        self.spin_for(self._spin_time)
        return self.node

    def __exit__(self, exc_type, exc, tb):
        # A signal (SIGINT, SIGTERM) shuts rclpy down under a running verb; whatever the verb
        # was doing then fails. That is the normal way to stop, not an error to show.
        stopped_by_signal = exc_type is not None and not rclpy.ok()
        try:
            self.node.destroy_node()
        except Exception:
            if not stopped_by_signal:
                raise
        finally:
            rclpy.try_shutdown()
        return stopped_by_signal and issubclass(exc_type, Exception)

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return
            rclpy.spin_once(self.node, timeout_sec=min(left, 0.05))


def wait_until(node, predicate, timeout=None, step=0.1):
    """Spin `node` until predicate() is true; return its last value (falsy on timeout)."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        value = predicate()
        if value or (deadline is not None and time.monotonic() >= deadline):
            return value
        rclpy.spin_once(node, timeout_sec=step)
