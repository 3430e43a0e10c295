"""The rest of rlp_description, without ROS traffic: stamps, /rlp/episode following, QoS,
image messages, the URDF, what the launch files share and every node's main()."""
import ast
import os
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from builtin_interfaces.msg import Time
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from std_msgs.msg import Header, String

from rlp_description import image_msgs, node_main, topics
from rlp_description.episodes import EPISODE_MAX_AHEAD_S, EpisodeFollower, FutureEpisode
from rlp_description.qos import EPISODE_QOS, SENSOR_QOS
from rlp_description.stamps import seconds_ahead, stamp_ns
from rlp_description.urdf import urdf_path

NOW_NS = 1_700_000_000 * 10**9


def episode(number, ns):
    return Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=str(number))


def test_stamps_are_nanoseconds():
    assert stamp_ns(Time(sec=3, nanosec=7)) == 3_000_000_007
    assert seconds_ahead(Time(sec=12), 10 * 10**9) == 2.0


def test_a_new_frame_id_starts_an_episode_and_older_frames_are_stale():
    follower = EpisodeFollower()
    assert not follower.is_stale(Time(sec=0))            # no episode yet: nothing is stale
    assert follower.update(episode(1, NOW_NS), NOW_NS)
    assert not follower.update(episode(1, NOW_NS), NOW_NS)     # the same one again (latched)
    assert follower.is_stale(episode(0, NOW_NS - 1).stamp)
    assert not follower.is_stale(episode(0, NOW_NS).stamp)
    assert follower.update(episode(2, NOW_NS + 10**9), NOW_NS) and follower.episode_id == '2'


def test_an_episode_stamped_far_ahead_is_refused_with_the_reason():
    follower = EpisodeFollower()
    ahead = NOW_NS + int((EPISODE_MAX_AHEAD_S + 1) * 1e9)
    with pytest.raises(FutureEpisode, match=r"ignored /rlp/episode '7': stamped 6.0 s ahead"):
        follower.update(episode(7, ahead), NOW_NS)
    assert follower.episode_id is None


def test_the_episode_topic_is_latched_and_camera_frames_best_effort():
    assert EPISODE_QOS.depth == 1 and EPISODE_QOS.reliability == ReliabilityPolicy.RELIABLE
    assert EPISODE_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert SENSOR_QOS.reliability == ReliabilityPolicy.BEST_EFFORT
    assert topics.CAMERA_IMAGE == '/camera/image_raw' and topics.EPISODE == '/rlp/episode'


def test_an_image_survives_encode_and_decode():
    rgb = np.random.default_rng(0).integers(0, 256, (image_msgs.IMAGE_SIZE, 80, 3), np.uint8)
    msg = image_msgs.encode(rgb, Header(frame_id=topics.CAMERA_FRAME))
    assert (msg.encoding, msg.width, msg.height, msg.step) == ('rgb8', 80, 96, 240)
    assert msg.header.frame_id == 'camera'
    assert np.array_equal(image_msgs.decode(msg), rgb)


def test_the_urdf_ships_with_the_package():
    path = urdf_path()
    assert os.path.isfile(path) and '<joint name="pan_joint"' in open(path).read()


@pytest.mark.parametrize('package, allowed', [
    ('rlp_description', set()),
    ('rlp_sim_pkg', {'rlp_description'}),
    ('rlp_perception_pkg', {'rlp_description'}),
    ('rlp_driver_pkg', {'rlp_description'}),
    ('rlp_policy_pkg', {'rlp_description', 'rlp_sim_pkg', 'rlp_perception_pkg'}),
])
def test_dependencies_point_one_way(package, allowed):
    """Each package imports only the rlp packages below it (the launch files name
    executables, which is no import)."""
    root = pathlib.Path(__file__).resolve().parents[1] / package
    imported = set()
    for path in root.rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ''] if isinstance(node, ast.ImportFrom) and not node.level else []
            imported |= {n.split('.')[0] for n in names if n.startswith('rlp_')}
    assert imported - {package} <= allowed, (package, imported)


class _StopsMidCallback(Node):
    """A timer callback that finds its context shut down under it, as a signal can do."""

    def __init__(self, fail_while_up=False):
        super().__init__('stops_mid_callback')
        self.pub = self.create_publisher(String, 'chatter', 10)
        self.fail_while_up = fail_while_up
        self.create_timer(0.01, self.on_timer)

    def on_timer(self):
        if self.fail_while_up:
            raise RuntimeError('a real bug')
        rclpy.shutdown()
        self.pub.publish(String(data='too late'))       # raises: the context is gone


def test_a_callback_racing_the_shutdown_is_a_normal_stop():
    assert node_main.run(_StopsMidCallback) == 0


def test_a_real_error_in_a_callback_still_raises():
    with pytest.raises(RuntimeError, match='a real bug'):
        node_main.run(lambda: _StopsMidCallback(fail_while_up=True))


# A node main() run in a fresh process, so that rclpy's signal handlers are its own. argv[1]
# says what goes wrong: 'quiet_shutdown' shuts the context down the way rclpy's signal thread
# does (no Python callback, nothing wakes the executor) while the executor sleeps in its wait;
# 'late_ctrl_c' lets a Ctrl-C land after the spin has ended, inside destroy_node.
_NODE_MAIN_CHILD = textwrap.dedent('''
    import linecache, os, signal, sys, threading, time
    import rclpy
    from rclpy.node import Node
    from rlp_description.node_main import run

    def main_thread_is_waiting():
        frame = sys._current_frames().get(threading.main_thread().ident)
        return frame is not None and 'wait_set.wait(' in linecache.getline(
            frame.f_code.co_filename, frame.f_lineno)

    def shut_down_while_waiting():
        deadline = time.monotonic() + 30
        while not main_thread_is_waiting():
            assert time.monotonic() < deadline, 'the executor never waited'
            time.sleep(0.01)    # polling the main thread's frame, bounded by the deadline
        rclpy.get_default_context().handle.shutdown()

    class Child(Node):
        def __init__(self):
            super().__init__('node_main_child')
            if sys.argv[1] == 'quiet_shutdown':
                threading.Thread(target=shut_down_while_waiting, daemon=True).start()
            else:
                self.create_timer(0.01, rclpy.shutdown)      # the spin ends on the shutdown...

        def destroy_node(self):
            if sys.argv[1] == 'late_ctrl_c':
                os.kill(os.getpid(), signal.SIGINT)          # ...and the Ctrl-C lands after it
            super().destroy_node()

    sys.exit(run(Child))
    ''')


@pytest.mark.parametrize('what', ['quiet_shutdown', 'late_ctrl_c'])
def test_every_way_a_stop_can_land_is_a_clean_exit(what):
    """Jazzy's signal thread wakes the executor before it shuts the context down, so a wait
    woken early can sleep again on a context that then goes down silently (a Ctrl-C that
    hung a launched node); and the KeyboardInterrupt of that Ctrl-C can land after the spin."""
    try:
        proc = subprocess.run([sys.executable, '-c', _NODE_MAIN_CHILD, what],
                              capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f'run() did not return after the shutdown:\n{e.stdout}\n{e.stderr}')
    assert (proc.returncode, proc.stderr) == (0, ''), proc.stdout + proc.stderr
