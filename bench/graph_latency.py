"""Camera frame to joint command across the simulated graph's processes, and each node's CPU.

The graph runs as a user runs it (`ros2 launch rlp_sim_pkg sim.launch.py policy:=servo`:
sim_node, perception_node and policy_node, three processes); this process is the fourth.
sim_node stamps each camera frame just before it publishes it, perception_node copies the
stamp onto /prr/image and policy_node onto its /rlp/joint_command, so a command is matched
to its frame by stamp and its latency is (time the command is received here - stamp), all on
one machine's clock. The same is measured for /camera/image_raw itself (one DDS hop: the
baseline) and /prr/image (after PRR). CPU share = CPU seconds / wall seconds of each node
process over the measured episodes (100 % = one core). Goal (issue 8): p99 under 10 ms.
"""
import os
import subprocess
import sys
import time

import numpy as np
import psutil

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

# A domain of its own, so a demo running beside it is not measured too.
os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import Image, JointState  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from rlp_description import topics as T  # noqa: E402
from rlp_description.qos import SENSOR_QOS  # noqa: E402
from rlp_policy_pkg.demo_run import FRAMES, stop  # noqa: E402
from rlp_policy_pkg.demo_run import GRAPH_NODES as NODES  # noqa: E402

GOAL_P99_MS = 10.0


class Meter(Node):
    """Receive times of each stage's messages, by the camera frame's stamp."""

    def __init__(self):
        super().__init__('graph_latency_meter')
        self.measuring = False
        self.arrivals = {'camera': {}, 'prr': {}, 'command': {}}
        self.create_subscription(Image, T.CAMERA_IMAGE, self.stage('camera'), SENSOR_QOS)
        self.create_subscription(Image, T.PRR_IMAGE, self.stage('prr'), 50)
        self.create_subscription(JointState, T.JOINT_COMMAND, self.stage('command'), 50)
        self.start_client = self.create_client(Trigger, T.START)

    def stage(self, name):
        def on_message(msg):
            now = time.time_ns()        # the clock sim_node stamps with (system time)
            if self.measuring:
                s = msg.header.stamp
                self.arrivals[name][s.sec * 1_000_000_000 + s.nanosec] = now
        return on_message


def spin_until(executor, predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise SystemExit(f'graph_latency: timed out waiting for {what}')
        executor.spin_once(timeout_sec=0.02)


def latencies_ms(arrivals):
    return np.array([(t - stamp) / 1e6 for stamp, t in arrivals.items()])


def stats(ms):
    return {'count': int(len(ms)), 'p50_ms': float(np.percentile(ms, 50)),
            'p99_ms': float(np.percentile(ms, 99)), 'max_ms': float(ms.max()),
            'mean_ms': float(ms.mean())}


def slowest(arrivals, count=10):
    """The slowest commands as (frame of its episode, ms): shows where a tail comes from."""
    ordered = sorted(arrivals.items())
    ms = [((t - stamp) / 1e6, k % FRAMES) for k, (stamp, t) in enumerate(ordered)]
    return [{'frame': frame, 'ms': round(v, 3)} for v, frame in sorted(ms, reverse=True)[:count]]


def node_processes(launch):
    found = {}
    for p in psutil.Process(launch.pid).children(recursive=True):
        cmd = ' '.join(p.cmdline())
        for name in NODES:
            if f'/{name}' in cmd and 'ros2' not in os.path.basename(p.cmdline()[0]):
                found[name] = p
    return found


def main():
    p = parser(__doc__.split('\n')[0])
    p.add_argument('--rate', type=float, default=20.0, help='camera frames per second')
    p.add_argument('--renderer', default='pybullet', choices=('pybullet', 'fast'))
    args = p.parse_args()
    episodes = 1 if args.quick else 4
    launch = subprocess.Popen(
        ['ros2', 'launch', 'rlp_sim_pkg', 'sim.launch.py', 'policy:=servo', 'tau:=1.0',
         f'rate:={args.rate}', f'renderer:={args.renderer}'],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
        start_new_session=True)
    rclpy.init(args=[])
    meter = None
    try:
        meter = Meter()
        executor = SingleThreadedExecutor()
        executor.add_node(meter)
        spin_until(executor, lambda: meter.start_client.service_is_ready()
                   and meter.count_publishers(T.JOINT_COMMAND) >= 1
                   and meter.count_publishers(T.PRR_IMAGE) >= 1, 60, 'the graph')
        spin_until(executor, lambda: len(node_processes(launch)) == len(NODES), 10,
                   'the node processes')
        procs = node_processes(launch)
        cpu0 = {n: sum(p.cpu_times()[:2]) for n, p in procs.items()}
        own0, wall0 = sum(psutil.Process().cpu_times()[:2]), time.monotonic()
        meter.measuring = True
        for _ in range(episodes):
            done = len(meter.arrivals['command'])
            future = meter.start_client.call_async(Trigger.Request())
            spin_until(executor, future.done, 10, '/rlp/start')
            spin_until(executor, lambda: len(meter.arrivals['command']) >= done + FRAMES,
                       3 * FRAMES / args.rate + 10, f'{FRAMES} joint commands')
        meter.measuring = False
        wall = time.monotonic() - wall0
        cpu = {n: 100.0 * (sum(p.cpu_times()[:2]) - cpu0[n]) / wall
               for n, p in procs.items()}
        cpu['measuring process'] = 100.0 * (sum(psutil.Process().cpu_times()[:2]) - own0) / wall
        stages = {name: stats(latencies_ms(a)) for name, a in meter.arrivals.items()}
    finally:
        if meter is not None:
            meter.destroy_node()
        rclpy.try_shutdown()
        stop(launch)

    period_ms = 1000.0 / args.rate
    command = stages['command']
    for name, label in (('camera', 'frame received (one hop)'), ('prr', '/prr/image received'),
                        ('command', 'joint command received')):
        s = stages[name]
        print(f'{label:28s} p50 {s["p50_ms"]:6.2f} ms  p99 {s["p99_ms"]:6.2f} ms  '
              f'max {s["max_ms"]:6.2f} ms  ({s["count"]} frames)')
    print('CPU share: ' + ', '.join(f'{n} {v:.1f} %' for n, v in cpu.items()))
    report('graph_latency', {
        'rate_hz': args.rate, 'renderer': args.renderer, 'episodes': episodes,
        'frames_per_episode': FRAMES, 'stages': stages, 'cpu_percent_of_one_core': cpu,
        'goal_p99_ms': GOAL_P99_MS, 'cores': len(os.sched_getaffinity(0)),
        'commands_within_one_frame': float(np.mean(latencies_ms(meter.arrivals['command'])
                                                   < period_ms)),
        'slowest_commands': slowest(meter.arrivals['command']),
    }, f'{command["p99_ms"]:.2f}', 'ms p99',
        f'camera frame -> joint command over 4 processes at {args.rate:g} Hz, '
        f'{command["count"]} frames; p50 {command["p50_ms"]:.2f} ms; goal p99 < {GOAL_P99_MS:g} ms; '
        f'CPU sim {cpu["sim_node"]:.0f} %, perception {cpu["perception_node"]:.0f} %, '
        f'policy {cpu["policy_node"]:.0f} %')


if __name__ == '__main__':
    main()
