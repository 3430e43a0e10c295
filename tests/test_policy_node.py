"""policy_node in-process with rclpy: a closed loop through a simulated plant, the laser
only during an episode, episode starts, x^d_0 and IK, bad images, and start-up errors.

The plant stands in for sim_node + perception_node: it owns a BatchedWorld and a PRR, sends
/joint_states and /prr/image for a frame, and steps the world once the node's command for
that frame (joint command and laser) has arrived, so the loop runs frame by frame.
"""
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until

ROOT = pathlib.Path(__file__).resolve().parents[1]
PKGS = [str(ROOT / p) for p in ('rlp_sim_pkg', 'rlp_perception_pkg', 'rlp_policy_pkg')]
sys.path[:0] = PKGS

from rlp_description import image_msgs  # noqa: E402
from rlp_description.kinematics import aim  # noqa: E402
from rlp_description.qos import EPISODE_QOS  # noqa: E402
from rlp_perception_pkg.prr import BatchPRR  # noqa: E402
from rlp_policy_pkg.actions import initial_target  # noqa: E402
from rlp_policy_pkg.policy_node import PolicyNode  # noqa: E402
from rlp_sim_pkg.batched_world import BatchedWorld  # noqa: E402


class Plant:
    """World + PRR behind topics, and a recorder of everything policy_node publishes."""

    def __init__(self, executor, pattern='circle', tau=0.0, seed=0):
        self.executor = executor
        self.node = Node('policy_test_plant', context=executor.context)
        executor.add_node(self.node)
        self.world = BatchedWorld(1)
        self.prr = BatchPRR(1)
        self.out = self.world.reset([seed], tau, pattern)
        self.image = self.prr.reset(self.frame())[0]
        self.stamp = 0
        self.commands, self.lasers, self.targets = [], [], []
        sub = self.node.create_subscription
        sub(JointState, '/rlp/joint_command', self.commands.append, 50)
        sub(Bool, '/rlp/laser', lambda m: self.lasers.append(m.data), 50)
        sub(PointStamped, '/policy/target', self.targets.append, 50)
        self.image_pub = self.node.create_publisher(Image, '/prr/image', 10)
        self.joint_pub = self.node.create_publisher(JointState, '/joint_states', 10)
        self.episode_pub = self.node.create_publisher(Header, '/rlp/episode', EPISODE_QOS)
        self.start_client = self.node.create_client(Trigger, '/policy/start')

    def frame(self):
        return np.ascontiguousarray(self.out.frames.transpose(0, 2, 3, 1))

    def connect(self):
        spin_until(self.executor, lambda: self.node.count_subscribers('/prr/image') >= 1
                   and self.node.count_publishers('/rlp/joint_command') >= 1
                   and self.start_client.service_is_ready())

    def start(self):
        future = self.start_client.call_async(Trigger.Request())
        spin_until(self.executor, future.done)
        assert future.result().success

    def episode(self, number, sec=0):
        """/rlp/episode as sim_node publishes it on /rlp/start."""
        self.episode_pub.publish(Header(stamp=Time(sec=sec), frame_id=str(number)))

    def send(self, msg=None):
        """Publish the current joints and image (or `msg`) with the next stamp."""
        self.stamp += 1
        stamp = Time(sec=self.stamp)
        joints = JointState(name=['pan_joint', 'tilt_joint'],
                            position=[float(v) for v in self.out.joints[0]])
        joints.header.stamp = stamp
        self.joint_pub.publish(joints)
        msg = msg or image_msgs.encode(self.image, Header())
        msg.header.stamp = stamp
        self.image_pub.publish(msg)
        return self.stamp

    def wait_command(self, count):
        """Spin until `count` commands, each with its laser and target, have arrived."""
        spin_until(self.executor, lambda: len(self.commands) >= count
                   and self.lasers.count(True) >= count and len(self.targets) >= count)
        return self.commands[count - 1]

    def step(self):
        """Move the world by the latest command and laser; PRR makes the next image."""
        targets = np.array([self.commands[-1].position])
        self.out = self.world.step(targets, np.array([self.lasers[-1]]))
        self.image = self.prr.step(self.frame()).image[0]


def policy_node(context, executor, **params):
    overrides = [Parameter(k, value=v) for k, v in {'policy': 'servo', **params}.items()]
    node = PolicyNode(context=context, parameter_overrides=overrides)
    executor.add_node(node)
    return node


def test_servo_node_traces_the_circle_in_closed_loop(context, executor):
    plant = Plant(executor)
    node = policy_node(context, executor)
    plant.connect()
    plant.episode(1)                                    # the graph-wide episode signal
    spin_until(executor, lambda: node.tracer.active)
    for frame in range(1, 257):
        plant.send()
        plant.wait_command(frame)
        plant.step()
    assert plant.out.remaining[0] < 0.3                 # the circle is traced
    spin_until(executor, lambda: plant.lasers[-1] is False)   # episode over: laser off
    assert not node.tracer.active and node.tracer.episodes == 1
    assert all(list(c.name) == ['pan_joint', 'tilt_joint'] for c in plant.commands)


def test_by_default_the_node_runs_the_shipped_model_and_it_traces_the_circle(
        context, executor):
    plant = Plant(executor)
    node = PolicyNode(context=context)                  # no parameters: the defaults
    executor.add_node(node)
    assert node.get_parameter('policy').value == 'rl' and node.tracer.policy.name == 'rl'
    assert node.tracer.policy.uses_tau_step                    # the shipped SDC model
    plant.connect()
    plant.episode(1)
    spin_until(executor, lambda: node.tracer.active)
    for frame in range(1, 257):
        plant.send()
        plant.wait_command(frame)
        plant.step()
    assert plant.out.remaining[0] < 0.3, f'remaining ratio {plant.out.remaining[0]:.3f}'
    spin_until(executor, lambda: plant.lasers[-1] is False)


def test_first_target_is_on_the_initial_beam_and_commands_follow_ik(context, executor):
    plant = Plant(executor, tau=1.0, seed=3)
    node = policy_node(context, executor)
    plant.connect()
    plant.start()
    stamp = plant.send()
    command = plant.wait_command(1)
    target = plant.targets[0]
    xd = np.array([target.point.x, target.point.y, target.point.z])
    # the servo's first action is 0 (the laser is not seen yet): x^d is x^d_0 itself
    np.testing.assert_allclose(xd, initial_target(plant.out.joints[0]), atol=1e-9)
    np.testing.assert_allclose(command.position, aim(xd), atol=1e-9)
    assert target.header.frame_id == 'rlp_base'
    assert command.header.stamp.sec == target.header.stamp.sec == stamp
    assert node.tracer.frames == 1


def test_laser_only_during_an_episode(context, executor):
    plant = Plant(executor)
    node = policy_node(context, executor, episode_frames=3)
    plant.connect()
    plant.send()                                        # no episode yet: ignored
    spin_until(executor, lambda: node.images_received == 1)
    assert node.tracer.frames == 0 and not node.tracer.active
    plant.start()
    for frame in range(1, 4):
        plant.send()
        plant.wait_command(frame)
        plant.step()
    spin_until(executor, lambda: plant.lasers and plant.lasers[-1] is False)
    plant.send()                                        # after the episode: ignored
    spin_until(executor, lambda: node.images_received == 5)
    assert node.tracer.frames == 3 and len(plant.commands) == 3 and plant.lasers[-1] is False
    assert plant.lasers.count(True) == 3                # one per command, none before
    assert not node.tracer.active


def test_episode_signal_starts_each_new_value_once(context, executor):
    plant = Plant(executor)
    plant.episode(5)                                    # before the node exists: latched
    node = policy_node(context, executor)
    plant.connect()
    spin_until(executor, lambda: node.tracer.episodes == 1)
    seen = node.episode_messages
    plant.episode(5)                                    # the same episode again
    spin_until(executor, lambda: node.episode_messages > seen)
    assert node.tracer.episodes == 1
    plant.episode(6)
    spin_until(executor, lambda: node.tracer.episodes == 2)
    plant.start()                                       # the service starts one too
    assert node.tracer.episodes == 3 and node.tracer.active


def test_images_stamped_before_the_episode_are_ignored(context, executor):
    plant = Plant(executor)
    node = policy_node(context, executor)
    plant.connect()
    plant.episode(1, sec=3)
    spin_until(executor, lambda: node.tracer.active)
    for _ in range(2):                                  # stamps 1 and 2: the old scene
        plant.send()
    spin_until(executor, lambda: node.images_received == 2)
    assert node.tracer.frames == 0
    stamp = plant.send()                                # stamp 3: the episode's first frame
    command = plant.wait_command(1)
    assert stamp == 3 and command.header.stamp.sec == 3
    np.testing.assert_allclose([plant.targets[0].point.x, plant.targets[0].point.y,
                                plant.targets[0].point.z],
                               initial_target(plant.out.joints[0]), atol=1e-9)


def test_bad_images_are_skipped_and_counted(context, executor):
    plant = Plant(executor)
    node = policy_node(context, executor)
    plant.connect()
    plant.start()
    small = image_msgs.encode(np.zeros((64, 64, 3), np.uint8), Header())
    bgr = image_msgs.encode(plant.image, Header())
    bgr.encoding = 'bgr8'
    short = image_msgs.encode(plant.image, Header())
    short.data = short.data[:-3]
    for msg in (small, bgr, short):
        plant.send(msg)
    plant.send()                                        # a good one after them
    plant.wait_command(1)
    assert len(plant.commands) == 1
    assert node.dropped == {'size': 1, 'encoding': 1, 'data': 1}
    # Each bad image sent /rlp/laser false and no command; the good one after them, true.
    spin_until(executor, lambda: plant.lasers and plant.lasers[-1] is True)
    assert plant.lasers[-4:] == [False, False, False, True]


def nan_joints(stamp):
    joints = JointState(name=['pan_joint', 'tilt_joint'], position=[float('nan'), 0.1])
    joints.header.stamp = Time(sec=stamp)
    return joints


def test_nan_joint_states_at_an_episode_start_wait_for_good_ones(context, executor):
    """Never a NaN command, never the laser on, until /joint_states are valid again."""
    plant = Plant(executor)
    node = policy_node(context, executor)
    plant.connect()
    plant.start()
    for stamp in (1, 2, 3):                 # each frame's joints are NaN, its image is fine
        plant.joint_pub.publish(nan_joints(stamp))
        msg = image_msgs.encode(plant.image, Header())
        msg.header.stamp = Time(sec=stamp)
        plant.image_pub.publish(msg)
    spin_until(executor, lambda: node.unsafe['joint_states'] == 3 and node._held is not None
               and node._held.header.stamp.sec == 3)
    assert not plant.commands and True not in plant.lasers and node.tracer.frames == 0
    plant.stamp = 3
    plant.send()                            # valid joints (stamp 4): the episode begins
    command = plant.wait_command(1)
    assert np.all(np.isfinite(command.position))
    np.testing.assert_allclose([plant.targets[0].point.x, plant.targets[0].point.y,
                                plant.targets[0].point.z],
                               initial_target(plant.out.joints[0]), atol=1e-9)


def test_nan_weights_switch_the_laser_off_every_frame(context, executor):
    """The real network with NaN weights: no command and /rlp/laser false for each frame."""
    import torch
    plant = Plant(executor)
    node = PolicyNode(context=context)                  # the shipped model
    executor.add_node(node)
    with torch.no_grad():
        for param in node.tracer.policy.actor.agent.parameters():
            param.fill_(float('nan'))
    plant.connect()
    plant.start()
    for frame in range(1, 4):
        plant.send()
        spin_until(executor, lambda: node.unsafe['action'] == frame and plant.lasers.count(False) >= frame)
    assert not plant.commands and True not in plant.lasers and node.tracer.frames == 3


def test_nan_weights_in_a_checkpoint_are_refused_at_load(context, tmp_path):
    import torch
    from rlp_policy_pkg.policies import default_model_path
    ckpt = torch.load(default_model_path(), map_location='cpu', weights_only=True)
    name = next(k for k, v in ckpt['model'].items() if v.is_floating_point())
    ckpt['model'][name] = torch.full_like(ckpt['model'][name], float('nan'))
    torch.save(ckpt, tmp_path / 'nan.pt')
    with pytest.raises(ValueError, match='non-finite values in'):
        PolicyNode(context=context, parameter_overrides=[
            Parameter('policy', value='rl'), Parameter('model', value=str(tmp_path / 'nan.pt'))])


def test_missing_model_is_a_one_line_error(context, tmp_path):
    with pytest.raises(ValueError, match='model not found'):
        PolicyNode(context=context, parameter_overrides=[
            Parameter('policy', value='rl'), Parameter('model', value=str(tmp_path / 'no.pt'))])
    with pytest.raises(ValueError, match="policy must be 'rl' or 'servo'"):
        PolicyNode(context=context, parameter_overrides=[Parameter('policy', value='dqn')])


def test_process_exits_2_with_one_line_for_a_missing_model(tmp_path):
    env = dict(__import__('os').environ, PYTHONPATH=':'.join(PKGS + [
        __import__('os').environ.get('PYTHONPATH', '')]))
    proc = subprocess.run(
        [sys.executable, '-m', 'rlp_policy_pkg.policy_node', '--ros-args',
         '-p', 'policy:=rl', '-p', f'model:={tmp_path / "no.pt"}'],
        env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    errors = [line for line in proc.stderr.splitlines() if 'policy_node' in line]
    assert errors == [f'policy_node: error: model not found: {tmp_path / "no.pt"}']


def test_an_episode_stamped_in_the_future_is_refused(context, executor, capfd):
    plant = Plant(executor)
    node = policy_node(context, executor)
    plant.connect()
    plant.episode(1, sec=2**31 - 1)                      # 2038: everything would be 'old'
    spin_until(executor, lambda: 'stamped' in capfd.readouterr().err)
    assert not node.tracer.active and node.tracer.episodes == 0
    plant.episode(2)                                     # a sane one still starts the graph
    spin_until(executor, lambda: node.tracer.active and node.tracer.episodes == 1)


def test_a_checkpoint_config_asking_for_huge_networks_is_refused_before_allocating(context, tmp_path):
    import torch
    from rlp_policy_pkg.policies import default_model_path
    ckpt = torch.load(default_model_path(), map_location='cpu', weights_only=True)
    ckpt['config']['hidden'] = 10 ** 7
    torch.save(ckpt, tmp_path / 'huge.pt')
    with pytest.raises(ValueError, match=r'hidden must be an integer in \[1, 2048\]'):
        PolicyNode(context=context, parameter_overrides=[
            Parameter('policy', value='rl'), Parameter('model', value=str(tmp_path / 'huge.pt'))])


def test_negative_episode_frames_are_refused(context):
    with pytest.raises(ValueError, match='episode_frames must be an integer >= 0'):
        PolicyNode(context=context, parameter_overrides=[
            Parameter('policy', value='servo'), Parameter('episode_frames', value=-3)])
