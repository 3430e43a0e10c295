"""End to end, simulated: `ros2 launch rlp_sim_pkg sim.launch.py` as a user runs it (sim_node,
perception_node and policy_node, each its own process), one /rlp/start, one episode.

The test process is a fourth node: it calls /rlp/start and listens to /rlp/episode,
/prr/image, /prr/remaining and /rlp/laser. Waits are deadlines; the launch and everything
it started are stopped by the ros2_process fixture whatever happens.
"""
import signal

import pytest
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Float32, Header
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until
from test_cli_support import wait_gone

EPISODE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
FRAMES = 256


def ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class Observer:
    """The test's node on the graph."""

    def __init__(self, executor):
        self.executor = executor
        self.node = Node('e2e_observer', context=executor.context)
        executor.add_node(self.node)
        self.image_stamps, self.remaining, self.lasers, self.episodes = [], [], [], []
        sub = self.node.create_subscription
        sub(Image, '/prr/image', lambda m: self.image_stamps.append(ns(m.header.stamp)), 50)
        sub(Float32, '/prr/remaining', lambda m: self.remaining.append(m.data), 50)
        sub(Bool, '/rlp/laser', lambda m: self.lasers.append(m.data), 50)
        sub(Header, '/rlp/episode', self.episodes.append, EPISODE_QOS)
        self.start_client = self.node.create_client(Trigger, '/rlp/start')

    def start_episode(self):
        future = self.start_client.call_async(Trigger.Request())
        spin_until(self.executor, lambda: future.done() and self.episodes, timeout=10)
        assert future.result().success, future.result().message
        return self.episodes[-1]


# policy '' is the launch file's default: policy_node's, the shipped model.
@pytest.mark.parametrize('policy', ['', 'servo'])
def test_sim_graph_traces_the_circle_and_ctrl_c_stops_every_process(
        executor, ros2_process, policy):
    graph = Observer(executor)
    launch = ros2_process('launch', 'rlp_sim_pkg', 'sim.launch.py', 'pattern:=circle',
                          'tau:=0.0', f'policy:={policy}')
    launch.wait_for_line(rf'policy_node: {policy or "rl"} policy on cpu', timeout=60)
    # Up: the service answers and frames flow through perception to us.
    spin_until(executor, lambda: graph.start_client.service_is_ready() and graph.remaining
               and graph.node.count_publishers('/rlp/joint_command') >= 1, timeout=60)
    children = launch.descendants()
    assert len(children) >= 3, launch.output

    episode = graph.start_episode()
    assert episode.frame_id == '1'
    start = ns(episode.stamp)
    laser_from = len(graph.lasers)
    # policy_node turns the laser on for the episode and off after its 256 frames.
    spin_until(executor, lambda: True in graph.lasers[laser_from:]
               and graph.lasers[-1] is False, timeout=3 * FRAMES / 20 + 10)
    frames = [t for t in graph.image_stamps if t >= start]
    assert FRAMES <= len(frames) <= FRAMES + 10
    seen = len(graph.image_stamps)
    spin_until(executor, lambda: len(graph.image_stamps) >= seen + 3)   # the last outputs
    assert graph.remaining[-1] < 0.3, f'remaining ratio {graph.remaining[-1]:.3f}'

    launch.send_signal(signal.SIGINT)                   # Ctrl-C
    assert launch.wait(timeout=30) == 0
    wait_gone(children, timeout=10)
    assert 'Traceback' not in launch.output
