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

Every process it started is stopped at the end (SIGINT to the launch, then SIGTERM and
SIGKILL to whatever is left), also on Ctrl-C or an error.
"""
import argparse
import csv
import math
import os
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

import numpy as np
import psutil
import rclpy
from geometry_msgs.msg import PointStamped
from rcl_interfaces.srv import SetParameters
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Float32, Header
from std_srvs.srv import Trigger

from rlp_description.qos import EPISODE_QOS
from rlp_description.stamps import stamp_ns
from rlp_perception_pkg.metrics import hausdorff_distance, mask_points
from rlp_perception_pkg.prr import PRR

from . import animation
from . import evaluation_figures as figs
from .bag_record import BagRecorder
from .evaluate import parse_patterns

GRAPH_NODES = ('sim_node', 'perception_node', 'policy_node')
START_TIMEOUT_S = 90.0          # pybullet and torch take a while to import on a slow machine
FRAMES = 256                    # policy_node's episode (its episode_frames)
AFTER_FRAMES = 3                # frames after the episode's end, so the last outputs are in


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


class Demo:

    def __init__(self, args, executor, node):
        self.args, self.executor, self.node = args, executor, node
        self.last_episode_id = None
        self.policy_name = args.policy or 'default'
        node.frame_ns = int(1e9 / args.rate)

    def spin_until(self, predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise RuntimeError(f'timed out after {timeout:g} s waiting for {what}')
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, client, request, what):
        self.spin_until(client.service_is_ready, 10.0, what)
        future = client.call_async(request)
        self.spin_until(future.done, 10.0, what)
        return future.result()

    def wait_for_graph(self, launch):
        log = os.path.join(self.args.out, 'launch.log')

        def up():
            if launch.poll() is not None:
                raise RuntimeError(f'the launch exited with code {launch.returncode}; see {log}')
            with open(log) as f:            # a node that fails at start-up says why there
                died = [line for line in f if 'process has died' in line or ': error: ' in line]
            if died:
                raise RuntimeError(f'a node failed to start: {died[0].strip()} (see {log})')
            names = {name for name, _ in self.node.get_node_names_and_namespaces()}
            return names.issuperset(GRAPH_NODES) and self.node.images \
                and self.node.start_client.service_is_ready() \
                and self.node.param_client.service_is_ready() \
                and self.node.count_publishers('/rlp/joint_command') >= 1
        self.spin_until(up, START_TIMEOUT_S, 'the graph to come up')

    def run_episode(self, number, pattern, seed):
        a, node = self.args, self.node
        request = SetParameters.Request(parameters=[
            Parameter('pattern', value=pattern).to_parameter_msg(),
            Parameter('tau', value=float(a.tau)).to_parameter_msg(),
            Parameter('seed', value=int(seed)).to_parameter_msg()])
        for result in self.call(node.param_client, request, '/sim_node/set_parameters').results:
            if not result.successful:
                raise RuntimeError(f'sim_node refused the parameters: {result.reason}')
        reply = self.call(node.start_client, Trigger.Request(), '/rlp/start')
        if not reply.success:
            raise RuntimeError(f'/rlp/start failed: {reply.message}')
        # The episode's stamp: every frame stamped from it on shows the new scene.
        self.spin_until(lambda: node.episode is not None and node.episode.frame_id
                        not in (None, self.last_episode_id), 10.0, '/rlp/episode')
        self.last_episode_id = node.episode.frame_id
        start = stamp_ns(node.episode.stamp)
        node.forget_before(start)
        wanted = FRAMES + AFTER_FRAMES
        # by stamp, not arrival: an old scene's frame that arrives after forget_before()
        # would otherwise be taken for the episode's first
        episode_frames = lambda: [f for f in node.images if f[0] >= start]  # noqa: E731
        self.spin_until(lambda: len(episode_frames()) >= wanted, 3.0 * wanted / a.rate + 20.0,
                        f'{wanted} /prr/image frames')
        frames = episode_frames()[:FRAMES]
        end = frames[-1][0]
        return self.measure(number, pattern, seed, start, frames, end)

    def measure(self, number, pattern, seed, start, frames, end):
        node = self.node
        first, last = frames[0][1], frames[-1][1]
        prr = PRR(*first.shape[:2])
        prr.reset(first)                      # what perception_node took as the pattern
        path = [node.pixels[t][:2] for t, _ in frames if t in node.pixels]
        path = np.array([p for p in path if math.isfinite(p[0]) and math.isfinite(p[1])],
                        np.float64).reshape(-1, 2)
        joints = [j for j in node.joints if start <= j[0] <= end]
        ep = SimpleNamespace(
            number=number, pattern=pattern, seed=seed, tau=self.args.tau, frames=len(frames),
            remaining=node.remaining,         # the laser is off by now: the episode's last
            hausdorff=hausdorff_distance(mask_points(prr.pattern), path),
            path=path, first_image=first, last_image=last, joints=joints, start=start)
        ep.remaining_gt = ep.remaining        # path_figure's label reads this field
        base = os.path.join(self.args.out, f'ep{number:02d}_{_slug(pattern)}')
        ep.png = figs.path_figure([ep], base + '.png', title=(
            f'episode {number}, tau {ep.tau:g}, seed {seed}, {self.policy_name}\n'
            f'Hausdorff {ep.hausdorff:.1f} px'), remaining_label='λ')
        camera = [(t, im) for t, im in node.camera if start <= t <= end]
        ep.gif = animation.write_gif(base + '.gif', camera, frames, node.pixels)
        ep.csv = base + '.csv'
        with open(ep.csv, 'w', newline='') as f:
            w = csv.writer(f)
            w.writerow(['t_s', 'pan_rad', 'tilt_rad', 'pan_vel_rad_s', 'tilt_vel_rad_s',
                        'laser_x_px', 'laser_y_px', 'laser_area_px'])
            for t, pan, tilt, vpan, vtilt in joints:
                x, y, area = node.pixels.get(t, (math.nan, math.nan, 0.0))
                w.writerow([f'{(t - start) / 1e9:.4f}', f'{pan:.6f}', f'{tilt:.6f}',
                            f'{vpan:.6f}', f'{vtilt:.6f}', f'{x:.3f}', f'{y:.3f}', f'{area:g}'])
        return ep


def _slug(pattern):
    return ''.join(c if c.isalnum() else '_' for c in os.path.basename(pattern))[:40]


def write_summary(episodes, args, policy_name, wall_s, late=(0, 0), bag=None):
    with open(os.path.join(args.out, 'summary.csv'), 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['episode', 'pattern', 'tau', 'seed', 'policy', 'frames', 'remaining',
                    'hausdorff_px', 'path_points', 'figure', 'trajectory', 'animation'])
        for e in episodes:
            w.writerow([e.number, e.pattern, e.tau, e.seed, policy_name, e.frames,
                        f'{e.remaining:.4f}', f'{e.hausdorff:.2f}', len(e.path),
                        os.path.basename(e.png), os.path.basename(e.csv),
                        os.path.basename(e.gif)])
    n = len(episodes)
    lines = [f'# Demo: {n} episode{"s" * (n != 1)}, {policy_name} policy, tau {args.tau:g}', '',
             f'{FRAMES} frames an episode at {args.rate:g} frames/s, '
             f'{args.renderer} renderer; wall time {wall_s:.0f} s; {late[0]} of {late[1]} '
             'joint commands arrived later than one frame.', '',
             '| episode | pattern | seed | remaining λ | Hausdorff (px) | animation |',
             '|---|---|---|---|---|---|']
    for e in episodes:
        gif = os.path.basename(e.gif)
        lines.append(f'| {e.number} | {figs.paper_label(e.pattern)} | {e.seed} | '
                     f'{e.remaining:.3f} | {e.hausdorff:.1f} | [{gif}]({gif}) |')
    if episodes:
        finite = [e.hausdorff for e in episodes if math.isfinite(e.hausdorff)]
        lines.append(f'| mean | | | {np.mean([e.remaining for e in episodes]):.3f} | '
                     f'{np.mean(finite) if finite else math.inf:.1f} | |')
    if bag is not None:
        lines += ['', f'The run\'s topics, as a rosbag2 in MCAP (`ros2 bag info {bag.path}`, '
                  f'`ros2 bag play {bag.path}`, or Foxglove): {sum(bag.counts.values())} '
                  f'messages, {_size_mb(bag.path):.1f} MB.', '',
                  '| topic | type | messages |', '|---|---|---|']
        lines += [f'| `{topic}` | {msgtype} | {bag.counts[topic]} |'
                  for topic, (msgtype, _) in bag.topics.items()]
    with open(os.path.join(args.out, 'summary.md'), 'w') as f:
        f.write('\n'.join(lines) + '\n')
    return '\n'.join(lines)


def _size_mb(path):
    return sum(f.stat().st_size for f in os.scandir(path) if f.is_file()) / 1e6


def launch_graph(args, log):
    cmd = ['ros2', 'launch', 'rlp_sim_pkg', 'sim.launch.py', f'tau:={args.tau}',
           f'seed:={args.seed}', f'renderer:={args.renderer}', f'rate:={args.rate}',
           f'policy:={args.policy}', f'model:={args.model}']
    # Its own session: a Ctrl-C reaches this process only, which then stops the graph in order.
    return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, env=dict(os.environ, PYTHONUNBUFFERED='1'))


def stop(launch, timeout=20.0):
    """SIGINT to the launch (it stops its nodes), then SIGTERM/SIGKILL to what is left."""
    try:
        family = [psutil.Process(launch.pid)] + psutil.Process(launch.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        family = []
    if launch.poll() is None:
        launch.send_signal(signal.SIGINT)
    try:
        launch.wait(timeout)
    except subprocess.TimeoutExpired:
        pass
    for sig in (signal.SIGTERM, signal.SIGKILL):
        alive = [p for p in family if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        if not alive:
            break
        for p in alive:
            try:
                p.send_signal(sig)
            except psutil.NoSuchProcess:
                pass
        psutil.wait_procs(alive, timeout=5.0)
    if launch.poll() is None:
        launch.wait(5.0)


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        patterns = parse_patterns(args.pattern)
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

    episodes, code = [], 0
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
            demo.policy_name = _policy_from_log(args.out) or demo.policy_name
            print(f'demo: graph up after {time.monotonic() - t0:.0f} s '
                  f'({demo.policy_name} policy)', flush=True)
            if args.bag:
                bag = BagRecorder(os.path.join(args.out, 'demo.bag')).subscribe(node)
            for number, pattern, seed in jobs:
                t = time.monotonic()
                e = demo.run_episode(number, pattern, seed)
                episodes.append(e)
                print(f'[{number:2d}/{count}] {figs.paper_label(pattern):22s} seed {seed:3d}  '
                      f'remaining {e.remaining:.3f}  Hausdorff {e.hausdorff:5.1f} px  '
                      f'({time.monotonic() - t:.1f} s)', flush=True)
            # launch may flush policy_node's start-up line only after the graph is up
            demo.policy_name = _policy_from_log(args.out) or demo.policy_name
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
    if episodes:
        late = (demo.node.late_commands, demo.node.commands)
        print(write_summary(episodes, args, demo.policy_name, wall, late, bag))
        print(f'demo: wrote {len(episodes)} figures, animations and trajectories, '
              f'{"demo.bag/, " if bag else ""}summary.md and summary.csv to {args.out}/ '
              f'in {wall:.0f} s', flush=True)
    return code


def _policy_from_log(out):
    """policy_node says which policy it runs ('policy_node: servo policy on cpu')."""
    try:
        with open(os.path.join(out, 'launch.log')) as f:
            for line in f:
                if 'policy_node: ' in line and ' policy on ' in line:
                    return line.split('policy_node: ')[-1].split(' policy on ')[0]
    except OSError:
        pass
    return None


if __name__ == '__main__':
    sys.exit(main())
