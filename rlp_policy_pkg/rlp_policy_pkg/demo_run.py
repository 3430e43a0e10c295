"""The demo's side of the simulated graph: start and stop it, drive its episodes, measure them.

    launch = launch_graph(args, log)              # ros2 launch rlp_sim_pkg sim.launch.py
    demo = Demo(args, executor, node)             # node: demo.Recorder, subscribed to the graph
    demo.wait_for_graph(launch)
    episode, recording = demo.run_episode(1, 'circle', 0, demo.policy_name())
    stop(launch)

An episode: the sim's pattern, tau and seed through /sim_node/set_parameters, /rlp/start,
then policy_node's FRAMES frames of /prr/image from the episode's stamp on. Every wait has a
deadline and fails with a RuntimeError that says what it waited for.
"""
import math
import os
import signal
import subprocess
import time
from dataclasses import dataclass

import numpy as np
import psutil
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from rlp_description.episodes import EPISODE_FRAMES
from rlp_description.stamps import stamp_ns
from rlp_perception_pkg.metrics import hausdorff_distance, mask_points
from rlp_perception_pkg.prr import PRR

from .episodes import Episode, is_learned
from .policies import policy_name

GRAPH_NODES = ('sim_node', 'perception_node', 'policy_node')
START_TIMEOUT_S = 90.0          # pybullet and torch take a while to import on a slow machine
SERVICE_TIMEOUT_S = 10.0        # a service of a graph that is up answers well within this
FRAMES = EPISODE_FRAMES         # policy_node's episode (its episode_frames default)
AFTER_FRAMES = 3                # frames after the episode's end, so the last outputs are in


@dataclass
class Recording:
    """One episode as the demo recorded it, by stamp (ns)."""
    start: int            # the episode's stamp (/rlp/episode)
    frames: list          # (stamp, I_reduce): the policy's FRAMES frames of /prr/image
    camera: list          # (stamp, image) of /camera/image_raw within the episode
    pixels: dict          # stamp -> laser (x, y, area) of /prr/laser_pixel
    joints: list          # (stamp, pan, tilt, pan velocity, tilt velocity) within the episode


class Demo:
    """Drives the graph through `node` (a demo.Recorder) on `executor`."""

    def __init__(self, args, executor, node):
        self.args, self.executor, self.node = args, executor, node
        self.last_episode_id = None
        node.frame_ns = int(1e9 / args.rate)
        self.policy_params = node.create_client(GetParameters, '/policy_node/get_parameters')

    def spin_until(self, predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise RuntimeError(f'timed out after {timeout:g} s waiting for {what}')
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, client, request, what, timeout=SERVICE_TIMEOUT_S):
        self.spin_until(client.service_is_ready, timeout, what)
        future = client.call_async(request)
        self.spin_until(future.done, timeout, what)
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

    def policy_name(self, timeout=SERVICE_TIMEOUT_S):
        """The policy policy_node runs, from its parameters policy and model, named as
        policy_node names it ('servo', 'rl' or the model file's stem)."""
        what = '/policy_node/get_parameters'
        reply = self.call(self.policy_params, GetParameters.Request(names=['policy', 'model']),
                          what, timeout)
        if len(reply.values) != 2:
            raise RuntimeError(f'{what} answered {len(reply.values)} values for policy, model')
        policy, model = (v.string_value for v in reply.values)
        return policy_name('servo' if policy == 'servo' else (model or 'rl'))

    def run_episode(self, number, pattern, seed, policy):
        """Episode `number` on the graph; `policy` names policy_node's policy in the
        Episode. -> (episodes.Episode, Recording)."""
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
        rec = Recording(start, frames, [(t, im) for t, im in node.camera if start <= t <= end],
                        node.pixels, [j for j in node.joints if start <= j[0] <= end])
        return self.measure(number, pattern, seed, policy, rec), rec

    def measure(self, number, pattern, seed, policy, rec):
        """The episode's remaining ratio (the graph's last /prr/remaining: there is no ground
        truth here, nor a reward) and the Hausdorff distance of its path."""
        first, last = rec.frames[0][1], rec.frames[-1][1]
        prr = PRR(*first.shape[:2])
        prr.reset(first)                      # what perception_node took as the pattern
        seen = [rec.pixels[t][:2] if t in rec.pixels else (math.nan, math.nan) for t, _ in rec.frames]
        seen = np.asarray(seen, np.float64).reshape(-1, 2)
        path = seen[np.isfinite(seen).all(axis=1)]
        steps = np.linalg.norm(np.diff(seen, axis=0), axis=1)   # NaN where a frame lacks the dot
        steps = steps[np.isfinite(steps)]
        return Episode(
            policy=policy, tau=self.args.tau, pattern=pattern, learned=is_learned(pattern),
            episode=number, seed=seed, remaining_gt=math.nan,
            remaining_prr=self.node.remaining,     # the laser is off by now: the episode's last
            hausdorff=hausdorff_distance(mask_points(prr.pattern), path),
            length=len(rec.frames), reward=math.nan, path=path, first_image=first,
            last_image=last, speed=float(steps.mean()) if len(steps) else math.nan)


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
