"""sim_node in-process with rclpy (isolated Context per test, deadlines), and under ros2 run."""
import math
import pathlib
import sys

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_sim_pkg'))

from rlp_description import kinematics as K  # noqa: E402
from rlp_sim_pkg.geometry import world_to_base  # noqa: E402
from rlp_description.qos import EPISODE_QOS  # noqa: E402
from rlp_description.stamps import stamp_ns  # noqa: E402
from rlp_sim_pkg.sim_node import SimNode  # noqa: E402

NAMES = ['pan_joint', 'tilt_joint']


def as_array(msg):
    return np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)


def red(img):
    return (img[..., 0] > 200) & (img[..., 1] < 60) & (img[..., 2] < 60)


class Probe:
    """The rest of the graph: commands in, images, joint states and episodes out, /rlp/start."""

    def __init__(self, executor):
        self.node = Node('sim_probe', context=executor.context)
        executor.add_node(self.node)
        self.executor = executor
        self.images, self.joints = [], []
        self.node.create_subscription(Image, '/camera/image_raw', self.images.append,
                                      qos_profile_sensor_data)
        self.node.create_subscription(JointState, '/joint_states', self.joints.append, 50)
        self.cmd = self.node.create_publisher(JointState, '/rlp/joint_command', 10)
        self.laser_pub = self.node.create_publisher(Bool, '/rlp/laser', 10)
        self.episodes = []
        self.node.create_subscription(Header, '/rlp/episode', self.episodes.append, EPISODE_QOS)
        self.start_client = self.node.create_client(Trigger, '/rlp/start')

    def command(self, positions, names=NAMES, stamp=None):
        msg = JointState(name=list(names), position=[float(v) for v in positions])
        if stamp is not None:
            msg.header.stamp = stamp
        self.cmd.publish(msg)

    def laser(self, on):
        self.laser_pub.publish(Bool(data=bool(on)))

    def spin_commanding(self, predicate, positions, laser=True, timeout=10.0, names=NAMES,
                        stamp=None):
        """Answers every new camera frame with a command and /rlp/laser, as policy_node does,
        until predicate(). Commands are unstamped (judged by their arrival) unless `stamp`."""
        answered = [len(self.images) - 1]

        def answer_then_check():
            if len(self.images) > answered[0]:
                answered[0] = len(self.images)
                if positions is not None:
                    self.command(positions, names, stamp)
                if laser is not None:
                    self.laser(laser)
            return predicate()
        spin_until(self.executor, answer_then_check, timeout)

    def fresh_images(self, count=3, timeout=10.0):
        """Wait for `count` new images; return the last (published after anything before)."""
        n = len(self.images)
        spin_until(self.executor, lambda: len(self.images) >= n + count, timeout)
        return as_array(self.images[-1])

    def start(self):
        spin_until(self.executor, lambda: self.start_client.service_is_ready(), 10)
        future = self.start_client.call_async(Trigger.Request())
        spin_until(self.executor, future.done, 10)
        return future.result()


@pytest.fixture
def sim(executor):
    node = SimNode(context=executor.context, parameter_overrides=[
        Parameter('rate', value=50.0), Parameter('renderer', value='fast')])
    executor.add_node(node)
    probe = Probe(executor)
    spin_until(executor, lambda: len(probe.images) >= 1 and len(probe.joints) >= 1, 15)
    return node, probe


def dot_pixel(img):
    return np.argwhere(red(img)).mean(axis=0)[::-1]        # (u, v)


def test_command_moves_joints_and_the_dot_goes_where_ik_says(sim):
    node, probe = sim
    scene = node.world.scene
    for xy in ([0.1, -0.1], [-0.12, 0.05]):
        target = scene.plane_to_world(np.array(xy))
        pan, tilt = K.inverse(world_to_base(target, scene.base_position, scene.base_yaw))

        def arrived():
            return probe.joints and np.allclose(probe.joints[-1].position, [pan, tilt], atol=1e-4)
        probe.spin_commanding(arrived, [pan, tilt])
        seen = len(probe.images)
        probe.spin_commanding(lambda: len(probe.images) >= seen + 3, [pan, tilt])
        uv, _ = scene.project(target)
        assert np.linalg.norm(dot_pixel(as_array(probe.images[-1])) - uv) < 1.5
    js = probe.joints[-1]
    assert list(js.name) == NAMES and len(js.velocity) == 2
    # beyond the limits: clamped
    probe.spin_commanding(lambda: np.allclose(
        probe.joints[-1].position, [K.PAN_LIMITS[1], K.TILT_LIMITS[0]], atol=1e-3), [3.0, -3.0])
    assert all(K.within_limits(*m.position) for m in probe.joints)


def lit(probe):
    return red(as_array(probe.images[-1])).any()


def test_laser_off_gives_no_red_pixels(sim):
    node, probe = sim
    here = list(probe.joints[-1].position)
    probe.spin_commanding(lambda: lit(probe), here, laser=True)
    probe.spin_commanding(lambda: not lit(probe), here, laser=False)
    seen = len(probe.images)
    probe.spin_commanding(lambda: len(probe.images) >= seen + 3, here, laser=False)
    assert not any(red(as_array(m)).any() for m in probe.images[seen:])


def test_laser_true_alone_or_with_bad_commands_never_lights_the_dot(sim):
    """The safety rule (docs/safety.md), as on the board: /rlp/laser alone keeps nothing lit."""
    node, probe = sim
    start = len(probe.images)
    for positions in (None, [math.nan, 0.0], [0.0, math.inf]):
        seen = len(probe.images)
        probe.spin_commanding(lambda: len(probe.images) >= seen + 10, positions, laser=True)
    assert not any(red(as_array(m)).any() for m in probe.images[start:])
    # The same scene lights up as soon as valid commands come with the requests.
    probe.spin_commanding(lambda: lit(probe), list(probe.joints[-1].position), laser=True)


def log_rendered(node):
    """(frame, laser on) of every frame sim_node renders from now on, on its own frame count."""
    rendered = []
    step = node.world.step

    def logged_step(targets, laser_on):
        rendered.append((node.frames + 1, laser_on))
        return step(targets, laser_on)
    node.world.step = logged_step
    return rendered


def test_watchdog_darkens_the_dot_200_ms_after_the_last_command(sim):
    """Frame n's command keeps the dot in frames n+1 .. n+3; frame n+4 is dark: 200 ms of
    simulated time, inside the 250 ms rule. The laser request goes on; commands stop. Checked
    on sim_node's frame count (what it rendered), so a slow executor cannot shift it."""
    node, probe = sim
    here = list(probe.joints[-1].position)
    probe.spin_commanding(lambda: lit(probe), here, laser=True)
    rendered = log_rendered(node)
    trips = node.laser.watchdog_trips
    seen = len(probe.images)
    probe.spin_commanding(lambda: len(probe.images) >= seen + 3, here, laser=True)
    start = node.frames
    probe.spin_commanding(lambda: node.frames >= start + 12, None, laser=True)
    last = node.laser.last_command              # the frame after which the last command arrived
    lit_frames = [f for f, on in rendered if on and f > last]
    assert lit_frames == [last + 1, last + 2, last + 3], (last, rendered)
    assert node.laser.watchdog_trips == trips + 1
    # And the images say so: dark for good, though /rlp/laser true still arrives every frame.
    n = len(probe.images)
    probe.spin_commanding(lambda: len(probe.images) >= n + 5, None, laser=True)
    assert not any(red(as_array(m)).any() for m in probe.images[n:])
    probe.spin_commanding(lambda: lit(probe), here, laser=True)     # fresh commands relight it


def test_a_command_answering_an_old_frame_is_stale_and_darkens_the_dot(sim):
    """A command stamped with a frame 3 or more frames before the last lights nothing, though it
    arrives at once: refused, counted, the laser off (as driver_node refuses an old stamp)."""
    node, probe = sim
    here = list(probe.joints[-1].position)
    probe.spin_commanding(lambda: lit(probe), here, laser=True)
    old = probe.images[-1].header.stamp
    seen = len(probe.images)
    probe.spin_commanding(lambda: len(probe.images) >= seen + 3, here, laser=True)
    rendered = log_rendered(node)
    stale = node.stale_commands
    probe.spin_commanding(lambda: node.stale_commands > stale, [0.3, 0.2], laser=True, stamp=old)
    arrived = node.frames                       # the first stale command came by this frame
    probe.spin_commanding(lambda: node.frames >= arrived + 6, [0.3, 0.2], laser=True, stamp=old)
    assert [on for frame, on in rendered if frame > arrived] == [False] * (node.frames - arrived)
    assert not np.allclose(probe.joints[-1].position, [0.3, 0.2], atol=1e-3)   # not followed
    probe.spin_commanding(lambda: lit(probe), here, laser=True)     # fresh commands relight it


def test_a_command_answers_the_frame_whose_stamp_it_carries(sim):
    """Frame by frame with the clock held (its timer stopped): a stamp between two frames
    answers the older one, an unstamped command or a later stamp the last one."""
    node, probe = sim
    spin_until(probe.executor, lambda: len(node._recent) == 3)
    node.timer.cancel()
    (t0, f0), (t1, f1), (t2, f2) = node._recent
    assert (f0, f1, f2) == (node.frames - 2, node.frames - 1, node.frames)
    here = list(probe.joints[-1].position)

    def time(ns):
        return Time(sec=ns // 10**9, nanosec=ns % 10**9)

    def answered(stamp):
        """The frame a valid command with this stamp answers (None: refused as stale)."""
        node.laser.reject()                     # last_command back to -inf
        stale = node.stale_commands
        probe.command(here, stamp=stamp)
        spin_until(probe.executor, lambda: node.laser.last_command > -math.inf
                   or node.stale_commands > stale)
        return None if node.stale_commands > stale else node.laser.last_command
    assert answered(time(t1)) == f1
    assert answered(time(t1 + (t2 - t1) // 2)) == f1
    assert answered(time(t2)) == f2
    assert answered(None) == f2                 # unstamped: its arrival
    assert answered(probe.node.get_clock().now().to_msg()) == f2
    assert answered(time(t0)) == f0
    assert answered(time(t0 - 1)) is None       # before the last three frames: stale


def test_start_with_a_seed_reproduces_the_first_image(sim):
    node, probe = sim
    node.set_parameters([Parameter('tau', value=1.0), Parameter('seed', value=7)])
    reply = probe.start()
    assert reply.success and 'seed 7' in reply.message
    first = probe.fresh_images()
    probe.command([0.3, 0.1])                                 # disturb the episode
    probe.fresh_images()
    reply = probe.start()                                     # no seed given: the next one
    assert 'seed 8' in reply.message
    other = probe.fresh_images()
    assert not np.array_equal(first, other)
    node.set_parameters([Parameter('seed', value=7)])
    assert 'seed 7' in probe.start().message
    assert np.array_equal(probe.fresh_images(), first)


def test_start_publishes_a_latched_episode_stamped_after_the_reset(sim):
    node, probe = sim
    assert probe.episodes == []                   # the scene at start-up is no episode
    for number in (1, 2):
        before = len(probe.images)
        reply = probe.start()
        assert reply.success and f'episode {number} started' in reply.message
        spin_until(probe.executor, lambda: len(probe.episodes) == number)
        episode = probe.episodes[-1]
        assert episode.frame_id == str(number)
        probe.fresh_images()
        # every frame published after the call is stamped at or after the episode
        after = [stamp_ns(m.header.stamp) for m in probe.images[before:]]
        assert after[-1] >= stamp_ns(episode.stamp)
        assert stamp_ns(probe.images[before - 1].header.stamp) < stamp_ns(episode.stamp)
        # the new scene's first frame comes a full period (1/50 s) after the episode header,
        # not at once, so the header (another topic) is there first
        first = min(t for t in after if t >= stamp_ns(episode.stamp))
        assert first - stamp_ns(episode.stamp) >= 0.9 * 1e9 / 50
    # a node that joins now still hears the current episode
    late = []
    peer = Node('sim_late_joiner', context=probe.executor.context)
    probe.executor.add_node(peer)
    peer.create_subscription(Header, '/rlp/episode', late.append, EPISODE_QOS)
    spin_until(probe.executor, lambda: late)
    assert [m.frame_id for m in late] == ['2']


def test_bad_commands_are_ignored_and_the_node_keeps_publishing(sim):
    node, probe = sim
    before = list(probe.joints[-1].position)
    for names, positions in [(['pan_joint', 'elbow'], [0.1, 0.1]), (NAMES, [0.1]),
                             (['pan_joint'], [0.2]), (['pan_joint', 'pan_joint'], [0.1, 0.1]),
                             (NAMES, [math.nan, 0.0]), (NAMES, [0.0, math.inf]), ([], [])]:
        probe.command(positions, names)
    probe.fresh_images(count=5)
    assert np.allclose(probe.joints[-1].position, before, atol=1e-3)
    probe.command([0.2, 0.1], ['tilt_joint', 'pan_joint'])   # a good one still works
    spin_until(probe.executor, lambda: np.allclose(probe.joints[-1].position, [0.1, 0.2], atol=1e-4))
    probe.command([0.0, 0.0], [])                            # positions in joint order
    spin_until(probe.executor, lambda: np.allclose(probe.joints[-1].position, [0.0, 0.0], atol=1e-4))


def test_bad_parameter_changes_are_refused_with_a_reason(sim):
    node, _ = sim
    for name, value, word in [('tau', 2.0, 'tau'), ('pattern', 'triangle', 'valid'),
                              ('renderer', 'vulkan', 'renderer'), ('rate', -1.0, 'rate'),
                              ('image_width', 3, 'image_width'), ('seed', -5, 'seed')]:
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and word in result.reason
    assert node.set_parameters([Parameter('pattern', value='spark')])[0].successful


def test_unknown_pattern_at_start_up_is_a_one_line_error(context):
    with pytest.raises(ValueError, match='valid: circle, .*spark'):
        SimNode(context=context, parameter_overrides=[Parameter('pattern', value='triangle')])


def test_ros2_run_sim_node_publishes_96x96_images(executor, ros2_process):
    sizes = []
    node = Node('sim_run_probe', context=executor.context)
    node.create_subscription(Image, '/camera/image_raw',
                             lambda m: sizes.append((m.width, m.height, m.encoding)),
                             qos_profile_sensor_data)
    executor.add_node(node)
    proc = ros2_process('run', 'rlp_sim_pkg', 'sim_node')
    spin_until(executor, lambda: len(sizes) >= 3, timeout=40)
    assert set(sizes) == {(96, 96, 'rgb8')}
    proc.wait_for_line(r'sim_node: pybullet renderer, 96x96')


@pytest.mark.parametrize('name, value', [
    ('pattern', 'superformula:m=0,n1=1'), ('pattern', 'superformula:m=inf,n1=1'),
    ('pattern', 'superformula:m=5,n1=1,turns=inf'), ('pattern', 'superformula:m=5,n1=1,turns=1e12'),
    ('pattern', 'superformula:m=5,n1=1,rho=exp900'), ('rate', 1.0e-300), ('rate', 1.0e-10)])
def test_hostile_parameters_are_refused_and_the_node_keeps_running(sim, name, value):
    node, probe = sim
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful and result.reason
    probe.fresh_images(count=3)                               # still publishing
    assert probe.start().success


def write_png(path, ink_box=(30, 30, 70, 70)):
    import cv2
    img = np.full((100, 100), 255, np.uint8)
    x0, y0, x1, y1 = ink_box
    cv2.rectangle(img, (x0, y0), (x1, y1), 0, 3)
    assert cv2.imwrite(str(path), img)


def test_a_png_pattern_is_read_once_when_set(sim, tmp_path):
    node, probe = sim
    png = tmp_path / 'square.png'
    write_png(png)
    assert node.set_parameters([Parameter('pattern', value=str(png))])[0].successful
    png.write_bytes(b'not a png any more')                    # replaced after it was set
    for _ in range(2):
        reply = probe.start()
        assert reply.success and 'square.png' in reply.message
    probe.fresh_images(count=2)


def test_huge_or_fake_pngs_are_refused_from_their_header(sim, tmp_path):
    node, _ = sim
    huge = tmp_path / 'huge.png'
    # a real PNG signature and IHDR for 20000 x 20000 px; the pixels are never read
    huge.write_bytes(b'\x89PNG\r\n\x1a\n' + (13).to_bytes(4, 'big') + b'IHDR'
                     + (20000).to_bytes(4, 'big') + (20000).to_bytes(4, 'big') + bytes(32))
    result = node.set_parameters([Parameter('pattern', value=str(huge))])[0]
    assert not result.successful and '20000 x 20000' in result.reason
    fake = tmp_path / 'fake.png'
    fake.write_bytes(b'GIF89a' + bytes(40))
    result = node.set_parameters([Parameter('pattern', value=str(fake))])[0]
    assert not result.successful and 'not a PNG' in result.reason


def test_a_hostile_pattern_at_start_up_is_a_one_line_error(context):
    with pytest.raises(ValueError, match='m=0 is outside'):
        SimNode(context=context, parameter_overrides=[
            Parameter('pattern', value='superformula:m=0,n1=1')])


def test_the_first_start_uses_the_seed_parameter(executor):
    """sim.launch.py's seed:= is the first episode's seed (the start-up scene is none)."""
    node = SimNode(context=executor.context, parameter_overrides=[
        Parameter('rate', value=50.0), Parameter('renderer', value='fast'), Parameter('seed', value=5)])
    executor.add_node(node)
    probe = Probe(executor)
    assert 'seed 5' in probe.start().message
    assert 'seed 6' in probe.start().message
