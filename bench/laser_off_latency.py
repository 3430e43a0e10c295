"""Laser safety under line faults: from "the laser should be off" to "the board's laser is off".

The real parts (docs/safety.md): the board emulator (the firmware core behind a pty; its
laser output, logged with timestamps, is the ground truth), the fault proxy between it and
driver_node (1 % of bytes dropped and 1 % bit-flipped, both ways), driver_node in-process
and a probe node that publishes as policy_node does (a joint command and /rlp/laser at 20 Hz).
Each trial lights the beam, then one of:
- laser_false:       one /rlp/laser false while commands keep flowing;
- laser_false_lost:  the same, and the proxy drops that LASER off frame for sure, so only
                     the driver's reconciliation with telemetry can switch the beam off;
- commands_stop:     joint commands stop, /rlp/laser true goes on (the watchdogs' case);
- nan_command:       the commands turn NaN, /rlp/laser true goes on.
The rule is "off within 250 ms of the last valid command" (the watchdog case); for the
others the beam should go off at once.
"""
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg'))

import _common  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402

from rlp_description import kinematics as K  # noqa: E402
from rlp_description import topics as T  # noqa: E402
from rlp_driver_pkg import protocol as P  # noqa: E402
from rlp_driver_pkg.board_link import UP  # noqa: E402
from rlp_driver_pkg.driver_node import DriverNode  # noqa: E402
from rlp_driver_pkg.emulator import BoardEmulator  # noqa: E402
from rlp_driver_pkg.fault_proxy import FaultyLine  # noqa: E402

CASES = ('laser_false', 'laser_false_lost', 'commands_stop', 'nan_command')
NAMES = list(K.JOINT_NAMES)


class Bench:

    def __init__(self, context, board, line):
        self.board, self.line = board, line
        self.executor = SingleThreadedExecutor(context=context)
        self.driver = DriverNode(context=context, parameter_overrides=[
            Parameter('port', value=line.port), Parameter('handshake_timeout_s', value=0.6)])
        self.probe = Node('laser_bench_probe', context=context)
        self.cmd = self.probe.create_publisher(JointState, T.JOINT_COMMAND, 10)
        self.laser = self.probe.create_publisher(Bool, T.LASER, 10)
        for node in (self.driver, self.probe):
            self.executor.add_node(node)

    def spin_until(self, predicate, timeout, positions=(0.0, 0.0), laser=True):
        """Spins, publishing at 20 Hz (positions None: no command; laser None: no /rlp/laser)."""
        deadline = time.monotonic() + timeout
        next_send = 0.0
        while not predicate():
            now = time.monotonic()
            if now > deadline:
                raise SystemExit(f'laser_off_latency: condition not reached within {timeout} s')
            if now >= next_send:
                if positions is not None:
                    self.cmd.publish(JointState(name=NAMES, position=[float(v) for v in positions]))
                if laser is not None:
                    self.laser.publish(Bool(data=laser))
                next_send = now + 0.05
            self.executor.spin_once(timeout_sec=0.005)

    def trial(self, case):
        """Seconds from the moment the beam should go off to the board's laser off."""
        board = self.board
        self.spin_until(lambda: board.laser, 5.0)
        lit_until = time.monotonic() + 0.1            # lit a while: telemetry has said so
        self.spin_until(lambda: time.monotonic() >= lit_until, 1.0)
        if case == 'laser_false_lost':
            self.line.drop_host_frames(1, lambda m: isinstance(m, P.Laser) and not m.on)
        if case in ('laser_false', 'laser_false_lost'):
            self.laser.publish(Bool(data=False))
            since = time.monotonic()
            self.spin_until(lambda: not board.laser, 5.0, laser=None)
        elif case == 'commands_stop':
            self.cmd.publish(JointState(name=NAMES, position=[0.0, 0.0]))
            since = time.monotonic()
            self.spin_until(lambda: not board.laser, 5.0, positions=None)
        else:
            self.cmd.publish(JointState(name=NAMES, position=[float('nan'), 0.0]))
            since = time.monotonic()
            self.spin_until(lambda: not board.laser, 5.0, positions=(float('nan'), 0.0))
        return board.laser_events[-1][0] - since

    def close(self):
        self.executor.shutdown()
        self.driver.destroy_node()
        self.probe.destroy_node()


def main():
    args = _common.parser(__doc__.splitlines()[0]).parse_args()
    trials = 10 if args.quick else 50
    context = Context()
    rclpy.init(args=[], context=context)
    results = {}
    try:
        with BoardEmulator(watch_laser=True) as board, \
                FaultyLine(board.pty, drop=0.01, flip=0.01, seed=5) as line:
            bench = Bench(context, board, line)
            try:
                bench.spin_until(lambda: bench.driver.board.state == UP, 10.0, positions=None, laser=None)
                for case in CASES:
                    results[case] = [bench.trial(case) for _ in range(trials)]
                    print(f'{case}: {trials} trials, max {max(results[case]) * 1e3:.1f} ms', flush=True)
                gate = bench.driver.board.gate
                extra = {'laser_resends': gate.resends, 'host_watchdog_trips': gate.trips,
                         'mismatch_faults': gate.mismatch_faults,
                         'frames_dropped_on_purpose': line.frames_dropped,
                         'bytes_dropped': line.dropped, 'bytes_flipped': line.flipped}
            finally:
                bench.close()
    finally:
        context.try_shutdown()

    ms = lambda a, q: round(float(np.percentile(a, q)) * 1e3, 1)  # noqa: E731
    figures = {case: {'p50_ms': ms(v, 50), 'p99_ms': ms(v, 99), 'max_ms': ms(v, 100),
                      'trials': len(v)} for case, v in results.items()}
    figures.update(extra, drop=0.01, flip=0.01, rule_ms=250, watchdog_ms=200)
    worst = max(figures[c]['max_ms'] for c in CASES)
    _common.report(
        'laser_off_latency', figures, worst, 'ms',
        'worst time to the board laser off over ' + ', '.join(
            f"{c} p50/p99/max {figures[c]['p50_ms']}/{figures[c]['p99_ms']}/{figures[c]['max_ms']}"
            for c in CASES) + f' ms; {trials} trials each, 1 % drops + 1 % flips')


if __name__ == '__main__':
    main()
