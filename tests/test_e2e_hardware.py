"""End to end, hardware side: `ros2 launch rlp_driver_pkg hardware.launch.py` (driver_node,
camera_node, perception_node, policy_node) against the board emulator behind a pty and a
generated MJPG video as the camera.

Commands must reach the emulated board (its telemetry, /joint_states, moves and the laser
goes on), the laser must go off when policy_node is killed (the driver's watchdog), and
Ctrl-C on the launch must leave no process. Deadlines only; the emulator, the launch and
everything it started are stopped by the ros2_process fixture whatever happens.
"""
import pathlib
import signal
import sys

import cv2
import psutil
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until
from test_cli_support import wait_gone

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_perception_pkg'))

from rlp_perception_pkg import synthetic  # noqa: E402


def write_video(path, frames=40):
    """A board with a circle and the red dot beside it, as a camera would see it (MJPG)."""
    scene = synthetic.random_scene(3, tau=0.0, pattern='circle')
    image = scene.render(dot_uv=(-0.15, 0.15))            # rgb8, 96 x 96
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), 20.0,
                             (image.shape[1], image.shape[0]))
    assert writer.isOpened()
    for _ in range(frames):
        writer.write(cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


class Observer:
    """The test's node: /rlp/start, and the board's side of the graph."""

    def __init__(self, executor):
        self.executor = executor
        self.node = Node('e2e_hw_observer', context=executor.context)
        executor.add_node(self.node)
        self.positions, self.laser = [], None
        self.node.create_subscription(JointState, '/joint_states',
                                      lambda m: self.positions.append(list(m.position)), 50)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.on_diagnostics, 10)
        self.start_client = self.node.create_client(Trigger, '/rlp/start')

    def on_diagnostics(self, msg):
        values = {kv.key: kv.value for kv in msg.status[0].values}
        self.laser = values.get('laser', self.laser)      # the board's own report

    def moved(self, by=0.02):
        return self.positions and max(
            abs(a - b) for a, b in zip(self.positions[0], self.positions[-1])) > by


def test_hardware_graph_drives_the_emulator_and_fails_safe(executor, ros2_process, tmp_path):
    board = ros2_process('run', 'rlp_driver_pkg', 'rlp_board_emulator')
    port = board.wait_for_line(r'^/dev/', timeout=10).strip()
    video = write_video(tmp_path / 'board.avi')
    graph = Observer(executor)
    launch = ros2_process('launch', 'rlp_driver_pkg', 'hardware.launch.py', f'port:={port}',
                          f'camera:={video}', 'loop:=true', 'policy:=servo')
    spin_until(executor, lambda: graph.start_client.service_is_ready() and graph.positions
               and graph.node.count_publishers('/rlp/joint_command') >= 1
               and graph.node.count_subscribers('/prr/image') >= 1, timeout=60)
    children = launch.descendants()
    assert len(children) >= 4, launch.output

    future = graph.start_client.call_async(Trigger.Request())
    spin_until(executor, future.done, timeout=10)
    assert future.result().success
    # The policy's commands reach the board: it moves and its laser is on.
    spin_until(executor, lambda: graph.moved() and graph.laser == 'on', timeout=20)

    policy = [p for p in children if 'policy_node' in ' '.join(p.cmdline())]
    assert len(policy) == 1, [p.cmdline() for p in children]
    policy[0].kill()                                     # no goodbye: the watchdog must act
    spin_until(executor, lambda: graph.laser == 'off', timeout=5)

    launch.send_signal(signal.SIGINT)                   # Ctrl-C
    launch.wait(timeout=30)
    wait_gone([p for p in children if p.pid != policy[0].pid], timeout=10)
    assert not psutil.pid_exists(policy[0].pid) or \
        psutil.Process(policy[0].pid).status() == psutil.STATUS_ZOMBIE
