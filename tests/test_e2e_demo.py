"""End to end, the demo as `make demo` runs it (one short episode): it brings the simulated
graph up as processes, writes its figures, animations, trajectories, bag and summary, stops
every process it started and exits 0. The ros2_process fixture stops anything left whatever
happens.
"""
import csv

import imageio.v3 as iio
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from test_cli_support import wait_gone


def test_demo_writes_its_outputs_and_leaves_no_process(ros2_process, tmp_path):
    out = tmp_path / 'out'
    demo = ros2_process('run', 'rlp_policy_pkg', 'demo', '--pattern', 'circle', '--tau', '0',
                        '--episodes', '1', '--policy', 'servo', '--renderer', 'fast',
                        '--out', str(out))
    demo.wait_for_line(r'^demo: graph up after', timeout=60)
    started = demo.descendants()              # ros2 launch and the three nodes
    assert len(started) >= 4, demo.output
    demo.wait_for_line(r'^\[ 1/1\] \(a\) circle .* remaining ', timeout=40)
    assert demo.wait(timeout=40) == 0, demo.output
    wait_gone(started, timeout=10)

    with open(out / 'summary.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1 and rows[0]['pattern'] == 'circle' and rows[0]['frames'] == '256'
    assert float(rows[0]['remaining']) < 0.3 and float(rows[0]['hausdorff_px']) < 20
    with open(out / rows[0]['trajectory'], newline='') as f:
        trajectory = list(csv.DictReader(f))
    assert 250 <= len(trajectory) <= 260 and 'pan_rad' in trajectory[0]
    assert (out / rows[0]['figure']).stat().st_size > 1000
    summary = (out / 'summary.md').read_text()
    assert '| (a) circle |' in summary and '[ep01_circle.gif](ep01_circle.gif)' in summary

    gif = iio.imread(out / rows[0]['animation'], index=None)     # camera | I_reduce, 3x
    assert gif.ndim == 4 and gif.shape[1] == 288 and gif.shape[2] > 2 * 288

    # the bag: every recorded topic with its type, the episode's frames, decodable
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(out / 'demo.bag') as bag:
        types = {c.topic: c.msgtype for c in bag.connections}
        counts = {c.topic: c.msgcount for c in bag.connections}
        image = joints = None
        for c, _, raw in bag.messages():
            if c.topic == '/prr/image' and image is None:
                image = store.deserialize_cdr(raw, c.msgtype)
            if c.topic == '/joint_states' and joints is None:
                joints = store.deserialize_cdr(raw, c.msgtype)
    assert types['/camera/image_raw'] == types['/prr/image'] == 'sensor_msgs/msg/Image'
    assert types['/rlp/joint_command'] == 'sensor_msgs/msg/JointState'
    assert types['/rlp/episode'] == 'std_msgs/msg/Header'
    for topic in ('/camera/image_raw', '/prr/image', '/prr/remaining', '/joint_states',
                  '/rlp/joint_command', '/rlp/laser'):
        assert counts[topic] >= 250, (topic, counts)          # the episode's 256 frames
    assert counts['/rlp/episode'] >= 1
    assert (image.width, image.height, image.encoding) == (96, 96, 'rgb8')
    assert list(joints.name) == ['pan_joint', 'tilt_joint']


@pytest.mark.parametrize('args, words', [(['--episodes', '-3'], '--episodes must be >= 0'),
                                         (['--tau', '2'], '--tau must lie in [0, 1]'),
                                         (['--pattern', ''], 'no pattern')])
def test_bad_demo_arguments_exit_2_before_starting_anything(args, words, capsys, tmp_path):
    from rlp_policy_pkg.demo import main
    assert main(args + ['--out', str(tmp_path / 'out')]) == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()
