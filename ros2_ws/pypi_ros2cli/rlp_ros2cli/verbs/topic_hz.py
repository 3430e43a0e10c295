"""`ros2 topic hz TOPIC`: the receive rate over a sliding window, printed once a second."""
import math
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import qos_profile_sensor_data

from ..cli_node import CliNode, add_spin_time_argument
from ..message_types import expand_topic_name, wait_for_topic_class

DEFAULT_WINDOW_SIZE = 10000


def add_arguments(parser):
    add_spin_time_argument(parser)
    parser.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    parser.add_argument('--window', '-w', dest='window_size', type=int,
                        default=DEFAULT_WINDOW_SIZE,
                        help='window size, in # of messages, for calculating rate '
                             f'(default: {DEFAULT_WINDOW_SIZE})')
    parser.add_argument('--filter', dest='filter_expr', default=None,
                        help='only measure messages matching the specified Python expression')
    parser.add_argument('--wall-time', dest='use_wtime', default=False, action='store_true',
                        help='calculates rate using wall time which can be helpful when clock '
                             'is not published during simulation')


class RateWindow:
    """Intervals between arrivals (ns), and when a new report is due (every 1 s of messages)."""

    def __init__(self, window_size):
        self.window_size = window_size
        self.times = []
        self.t0 = None
        self.tn = None
        self.last_printed = 0

    def add(self, now_ns):
        # a clock that went back (a simulation restarted) starts over from this message; ros2cli
        # checks against the first message only, which lets a jump to mid-window append a
        # negative interval and holds the next report until the old time comes round again
        if self.tn is None or now_ns < self.tn:
            self.t0 = self.tn = now_ns
            self.times = []
            self.last_printed = 0
            return
        self.times.append(now_ns - self.tn)
        self.tn = now_ns
        if len(self.times) > self.window_size:
            self.times.pop(0)

    def report(self):
        """(rate, min, max, std dev, n) in Hz and seconds, or None when nothing new is due."""
        if not self.times:
            return None
        if self.last_printed == 0:
            self.last_printed = self.tn
            return None
        if self.tn < self.last_printed + 1e9:
            return None
        n = len(self.times)
        mean = sum(self.times) / n
        rate = 1e9 / mean if mean > 0 else 0.0
        std_dev = math.sqrt(sum((x - mean) ** 2 for x in self.times) / n)
        self.last_printed = self.tn
        return rate, min(self.times) * 1e-9, max(self.times) * 1e-9, std_dev * 1e-9, n


def main(args):
    topic = expand_topic_name(args.topic_name)
    try:
        with CliNode(args) as node:
            msg_class = wait_for_topic_class(node, topic)
            if msg_class is None:
                return 'Could not determine the type for the passed topic'
            window = RateWindow(args.window_size)
            clock = node.get_clock()

            def on_message(msg):
                if args.filter_expr is None or eval(args.filter_expr, {'m': msg}):
                    window.add(time.monotonic_ns() if args.use_wtime
                               else clock.now().nanoseconds)

            def print_hz():
                stats = window.report()
                if stats is not None:
                    print('average rate: %.3f\n\tmin: %.3fs max: %.3fs std dev: %.5fs window: %s'
                          % stats, flush=True)

            node.create_subscription(msg_class, topic, on_message, qos_profile_sensor_data)
            node.create_timer(1.0, print_hz)
            while rclpy.ok():
                rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    return 0
