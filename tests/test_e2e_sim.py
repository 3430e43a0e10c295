"""End to end, simulated: `ros2 launch rlp_sim_pkg sim.launch.py` as a user runs it (sim_node,
perception_node and policy_node, each its own process), one /rlp/start, one episode.

The test process is a fourth node: it calls /rlp/start and listens to /rlp/episode,
/prr/image, /prr/remaining and /rlp/laser. Waits are deadlines; the launch and everything
it started are stopped by the ros2_process fixture whatever happens.
"""
import signal

import pytest
from rclpy.node import Node
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Float32, Header
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until
from rlp_description.qos import EPISODE_QOS
from rlp_description.stamps import stamp_ns as ns
from test_cli_support import wait_gone

FRAMES = 256


class Observer:
    """The test's node on the graph."""

    def __init__(self, executor):
        self.executor = executor
        self.node = Node('e2e_observer', context=executor.context)
        executor.add_node(self.node)
        self.image_stamps, self.remaining, self.lasers, self.episodes = [], [], [], []
        self.commands = []                          # /rlp/joint_command stamps
        sub = self.node.create_subscription
        sub(Image, '/prr/image', lambda m: self.image_stamps.append(ns(m.header.stamp)), 50)
        sub(JointState, '/rlp/joint_command', lambda m: self.commands.append(ns(m.header.stamp)), 50)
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
    seen = len(graph.image_stamps)
    spin_until(executor, lambda: len(graph.image_stamps) >= seen + 3)   # the last outputs
    # One command a frame of the episode, each stamped with the image it answers.
    assert len([t for t in graph.commands if t >= start]) == FRAMES
    assert graph.remaining[-1] < 0.3, f'remaining ratio {graph.remaining[-1]:.3f}'

    launch.send_signal(signal.SIGINT)                   # Ctrl-C
    assert launch.wait(timeout=30) == 0
    wait_gone(children, timeout=10)
    assert 'Traceback' not in launch.output


def test_killing_policy_node_darkens_the_simulated_laser_for_good(executor, ros2_process):
    """sim_node applies the board's rule: the last command keeps the dot lit for the watchdog's
    frames at most, then it is dark for good though nothing said so, as the hardware graph is
    200 ms after its last command (docs/safety.md). How many frames exactly is
    test_sim_node's, on the sim's frame count: here the command's way through three processes
    decides in which frame it arrived."""
    from rclpy.qos import qos_profile_sensor_data
    import numpy as np

    graph = Observer(executor)
    frames, commands = [], []                      # (stamp ns, dot seen), command stamps

    def on_frame(msg):
        img = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)
        dot = (img[..., 0] > 200) & (img[..., 1] < 60) & (img[..., 2] < 60)
        frames.append((ns(msg.header.stamp), bool(dot.any())))
    graph.node.create_subscription(Image, '/camera/image_raw', on_frame, qos_profile_sensor_data)
    graph.node.create_subscription(JointState, '/rlp/joint_command',
                                   lambda m: commands.append(ns(m.header.stamp)), 50)
    launch = ros2_process('launch', 'rlp_sim_pkg', 'sim.launch.py', 'policy:=servo',
                          'renderer:=fast')
    spin_until(executor, lambda: graph.start_client.service_is_ready() and graph.remaining
               and graph.node.count_publishers('/rlp/joint_command') >= 1, timeout=60)
    policy = [p for p in launch.descendants() if 'policy_node' in ' '.join(p.cmdline())]
    assert len(policy) == 1
    graph.start_episode()
    spin_until(executor, lambda: len(commands) >= 20 and frames[-1][1], timeout=30)
    policy[0].kill()                               # mid-episode, no goodbye
    policy[0].wait(timeout=10)
    seen = len(frames)
    spin_until(executor, lambda: len(frames) >= seen + 12, timeout=20)
    after = [dot for stamp, dot in frames if stamp > commands[-1]]
    lit = [i for i, dot in enumerate(after) if dot]
    assert len(after) >= 12 and not any(after[-8:]), after      # dark for good
    assert lit == list(range(len(lit))), after                  # lit only until it went dark
