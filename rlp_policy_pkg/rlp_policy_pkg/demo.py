"""demo: the tracing graph at work, end to end, as `make demo` runs it.

    ros2 run rlp_policy_pkg demo                                 # every learned pattern, tau 1
    ros2 run rlp_policy_pkg demo --pattern circle,lemniscate --tau 0 --episodes 4 --policy servo

It starts the simulated graph as separate processes (`ros2 launch rlp_sim_pkg
sim.launch.py`: sim_node, perception_node, policy_node) and, in this process, a ROS node
that drives and records it. For each episode it sets the sim's pattern, tau and seed
through sim_node's parameter service, calls /rlp/start and records /camera/image_raw,
/prr/image, /prr/laser_pixel, /prr/remaining and /joint_states from the episode's stamp on,
for the policy's 256 frames. Written to --out (default out/):

    epNN_<pattern>.png   the laser path over the initial pattern, and the reduced pattern
    epNN_<pattern>.gif   the episode: the camera image with the path growing, beside I_reduce
    epNN_<pattern>.csv   per frame: time, joint positions and velocities, laser pixel
    demo.bag/            the run's topics as a rosbag2 (MCAP): `ros2 bag play out/demo.bag`
    summary.csv, summary.md   remaining ratio and Hausdorff distance per episode
    launch.log           what the graph's processes printed

This module is the command line and the recording node; demo_run.py starts, drives and
stops the graph, demo_report.py writes the files. Every process it started is stopped at
the end (SIGINT to the launch, then SIGTERM and SIGKILL to whatever is left), also on
Ctrl-C or an error.
"""
import argparse
import math
import os
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PointStamped
from rcl_interfaces.srv import SetParameters
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Float32, Header
from std_srvs.srv import Trigger

from rlp_description.qos import EPISODE_QOS
from rlp_description.stamps import stamp_ns
from rlp_sim_pkg.patterns import parse_list

from .bag_record import BagRecorder
from .demo_report import slug, write_episode, write_summary
from .demo_run import FRAMES, Demo, launch_graph, stop
from .evaluation_figures import paper_label



def build_parser():
    p = argparse.ArgumentParser(prog='demo', description=__doc__.split('\n\n')[0])
    p.add_argument('--pattern', default='learned',
                   help='comma-separated names, groups (learned: the default, unlearned, all), '
                        'superformula specs or PNG paths')
    p.add_argument('--tau', type=float, default=1.0, help='randomization level (default 1)')
    p.add_argument('--episodes', type=int, default=0,
                   help='number of episodes (default: one per pattern; patterns repeat)')
    p.add_argument('--policy', default='', choices=('', 'rl', 'servo'),
                   help="default: policy_node's ('rl', the shipped model)")
    p.add_argument('--model', default='', help='checkpoint for --policy rl')
    p.add_argument('--seed', type=int, default=0, help='seed of the first episode (then +1)')
    # Twice real time: a command still reaches sim_node well before its next frame (p99 8 ms,
    # bench/graph_latency.py), so the loop is the one at 20 Hz; late commands are counted.
    p.add_argument('--rate', type=float, default=40.0,
                   help='sim frames per wall-clock second (default 40; 20 = real time)')
    p.add_argument('--renderer', default='pybullet', choices=('pybullet', 'fast'))
    p.add_argument('--out', default='out', help='output directory (default out/)')
    p.add_argument('--bag', default=True, action=argparse.BooleanOptionalAction,
                   help='record the topics into OUT/demo.bag (default: yes)')
    return p


class Recorder(Node):
    """Drives the graph (/sim_node/set_parameters, /rlp/start) and records its outputs."""

    def __init__(self):
        super().__init__('demo')
        self.images = []            # (stamp ns, H x W x 3) in arrival order: /prr/image
        self.camera = []            # the same from /camera/image_raw
        self.pixels = {}            # stamp ns -> (x, y, area)
        self.joints = []            # (stamp ns, pan, tilt, pan velocity, tilt velocity)
        self.remaining = None       # the latest /prr/remaining
        self.commands = 0           # /rlp/joint_command received
        self.late_commands = 0      # ... more than one frame after their frame's stamp
        self.frame_ns = None        # one frame period, set by Demo
        self.episode = None         # the latest /rlp/episode
        self.create_subscription(Image, '/prr/image', self.on_image, 50)
        self.create_subscription(Image, '/camera/image_raw', self.on_camera,
                                 qos_profile_sensor_data)
        self.create_subscription(PointStamped, '/prr/laser_pixel', self.on_pixel, 50)
        self.create_subscription(Float32, '/prr/remaining', self.on_remaining, 50)
        self.create_subscription(JointState, '/joint_states', self.on_joints, 50)
        self.create_subscription(JointState, '/rlp/joint_command', self.on_command, 50)
        self.create_subscription(Header, '/rlp/episode', self.on_episode, EPISODE_QOS)
        self.start_client = self.create_client(Trigger, '/rlp/start')
        self.param_client = self.create_client(SetParameters, '/sim_node/set_parameters')

    def on_image(self, msg):
        image = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)
        self.images.append((stamp_ns(msg.header.stamp), image))

    def on_camera(self, msg):
        image = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)
        self.camera.append((stamp_ns(msg.header.stamp), image))

    def on_pixel(self, msg):
        self.pixels[stamp_ns(msg.header.stamp)] = (msg.point.x, msg.point.y, msg.point.z)

    def on_remaining(self, msg):
        self.remaining = float(msg.data)

    def on_joints(self, msg):
        names = list(msg.name)
        try:
            i, j = names.index('pan_joint'), names.index('tilt_joint')
            velocity = list(msg.velocity) or [math.nan] * len(names)
            self.joints.append((stamp_ns(msg.header.stamp), msg.position[i], msg.position[j],
                                velocity[i], velocity[j]))
        except (ValueError, IndexError):
            pass

    def on_episode(self, msg):
        self.episode = msg

    def on_command(self, msg):
        # A command later than a frame is applied a frame late: the loop would differ from 20 Hz.
        self.commands += 1
        if self.frame_ns and time.time_ns() - stamp_ns(msg.header.stamp) > self.frame_ns:
            self.late_commands += 1

    def forget_before(self, ns):
        """Drop what came before `ns`: memory stays flat over many episodes."""
        self.images = [(t, im) for t, im in self.images if t >= ns]
        self.camera = [(t, im) for t, im in self.camera if t >= ns]
        self.pixels = {t: p for t, p in self.pixels.items() if t >= ns}
        self.joints = [j for j in self.joints if j[0] >= ns]


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        patterns = parse_list(args.pattern)
        if args.episodes < 0:
            raise ValueError(f'--episodes must be >= 0 (0: one per pattern), got {args.episodes}')
        if not 0.0 <= args.tau <= 1.0:
            raise ValueError(f'--tau must lie in [0, 1], got {args.tau}')
    except ValueError as e:
        print(f'demo: {e}', file=sys.stderr)
        return 2
    count = args.episodes or len(patterns)
    jobs = [(k + 1, patterns[k % len(patterns)], args.seed + k) for k in range(count)]
    os.makedirs(args.out, exist_ok=True)
    t0 = time.monotonic()
    print(f'demo: {count} episodes of {FRAMES} frames at tau {args.tau:g}; '
          f'starting the simulated graph (log: {args.out}/launch.log)', flush=True)

    runs, code = [], 0
    with open(os.path.join(args.out, 'launch.log'), 'w') as log:
        launch = launch_graph(args, log)
        rclpy.init(args=[])                 # not sys.argv: those are the demo's
        node = bag = None
        try:
            node = Recorder()
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            demo = Demo(args, executor, node)
            demo.wait_for_graph(launch)
            policy = demo.policy_name()
            print(f'demo: graph up after {time.monotonic() - t0:.0f} s '
                  f'({policy} policy)', flush=True)
            if args.bag:
                bag = BagRecorder(os.path.join(args.out, 'demo.bag')).subscribe(node)
            for number, pattern, seed in jobs:
                t = time.monotonic()
                e, rec = demo.run_episode(number, pattern, seed, policy)
                files = write_episode(os.path.join(args.out, f'ep{number:02d}_{slug(pattern)}'),
                                      e, rec)
                runs.append((e, files))
                print(f'[{number:2d}/{count}] {paper_label(pattern):22s} seed {seed:3d}  '
                      f'remaining {e.remaining_prr:.3f}  Hausdorff {e.hausdorff:5.1f} px  '
                      f'({time.monotonic() - t:.1f} s)', flush=True)
        except (KeyboardInterrupt, ExternalShutdownException):
            print('demo: interrupted; stopping the graph', flush=True)
            code = 130
        except RuntimeError as e:
            print(f'demo: error: {e}', file=sys.stderr, flush=True)
            code = 1
        finally:
            if bag is not None:
                bag.close(node)             # metadata.yaml: a readable bag even on Ctrl-C
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
            stop(launch)
    wall = time.monotonic() - t0
    if runs:
        late = (node.late_commands, node.commands)
        print(write_summary(runs, args, policy, wall, late, bag))
        print(f'demo: wrote {len(runs)} figures, animations and trajectories, '
              f'{"demo.bag/, " if bag else ""}summary.md and summary.csv to {args.out}/ '
              f'in {wall:.0f} s', flush=True)
    return code


if __name__ == '__main__':
    sys.exit(main())
