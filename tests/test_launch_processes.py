"""`ros2 launch` as a user runs it: each node its own process, Ctrl-C stops them all.

Children are found with psutil while the launch runs, so the tests can check afterwards
that none is left, whatever the way the launch ended.
"""
import pathlib
import signal
import time
import uuid

import pytest

from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import String

from rclpy_helpers import spin_until
from test_cli_support import (
    make_fake_package, prefix_env, run_ros2, wait_gone)

LAUNCH_DIR = pathlib.Path(__file__).parent / 'launch_files'
TWO_NODES = str(LAUNCH_DIR / 'two_nodes.launch.py')


def wait_for_children(proc, count, timeout=20.0):
    deadline = time.monotonic() + timeout
    while True:
        children = proc.descendants()
        if len(children) >= count:
            return children
        assert time.monotonic() < deadline, f'{len(children)} children; output:\n{proc.output}'
        time.sleep(0.05)  # polling the process table, bounded by the deadline above


def test_two_node_launch_runs_both_with_parameter_and_remapping(executor, ros2_process, chatter_env):
    topic = f'/launch_chatter_{uuid.uuid4().hex[:8]}'
    arrivals = []
    node = Node('launch_test_listener', context=executor.context)
    node.create_subscription(String, topic, lambda m: arrivals.append(time.monotonic()), 10)
    executor.add_node(node)
    launch = ros2_process('launch', TWO_NODES, 'rate:=10.0', f'topic:={topic}', env=chatter_env)
    launch.wait_for_line(r'^\[INFO\] \[launch\]: All log files can be found below ')
    launch.wait_for_line(rf'^\[INFO\] \[launch.user\]: talker rate: 10.0 Hz on {topic}$')
    launch.wait_for_line(r'^\[INFO\] \[talker-1\]: process started with pid \[\d+\]$')
    launch.wait_for_line(r'^\[INFO\] \[listener-2\]: process started with pid \[\d+\]$')
    # The talker publishes on the remapped topic, with the rate given as a launch argument
    # (its own default is 2.0 Hz, the launch file's 5.0).
    spin_until(executor, lambda: len(arrivals) >= 3, timeout=20)
    params = AsyncParameterClient(node, 'talker')
    answer = params.get_parameters(['rate'])
    spin_until(executor, answer.done, timeout=20)
    assert answer.result().values[0].double_value == 10.0
    launch.wait_for_line(r'^\[talker-1\] \[INFO\] \[[\d.]+\] \[talker\]: Publishing: ')
    # emulate_tty: the listener writes to a terminal, so rcutils colours the line
    launch.wait_for_line(r'^\[listener-2\] (\x1b\[[\d;]*m)?\[INFO\] \[[\d.]+\] \[listener\]: '
                         'I heard: ')

    children = wait_for_children(launch, 2)
    launch.send_signal(signal.SIGINT)
    assert launch.wait(timeout=30) == 0
    wait_gone(children, timeout=10)
    output = launch.output
    for line in ('[WARNING] [launch]: user interrupted with ctrl-c (SIGINT)',
                 "[INFO] [talker-1]: sending signal 'SIGINT' to process[talker-1]",
                 '[INFO] [talker-1]: process has finished cleanly',
                 '[INFO] [listener-2]: process has finished cleanly'):
        assert line in output, f'{line!r} missing from:\n{output}'


def test_sigterm_to_launch_also_stops_every_process(ros2_process, chatter_env):
    launch = ros2_process('launch', TWO_NODES, env=chatter_env)
    children = wait_for_children(launch, 2)
    launch.wait_for_line(r'\[listener-2\].*I heard')
    launch.send_signal(signal.SIGTERM)
    assert launch.wait(timeout=30) == 0
    wait_gone(children, timeout=10)


def test_processes_ignoring_sigint_are_escalated_to_sigterm_then_sigkill(ros2_process):
    launch = ros2_process('launch', str(LAUNCH_DIR / 'stubborn.launch.py'))
    launch.wait_for_line(r'^\[no_sigint-1\] ready$')
    launch.wait_for_line(r'^\[no_sigterm-2\] ready$')
    children = wait_for_children(launch, 3)
    launch.send_signal(signal.SIGINT)
    assert launch.wait(timeout=30) == 0
    wait_gone(children, timeout=10)
    output = launch.output
    assert ("[ERROR] [no_sigint-1]: process[no_sigint-1] failed to terminate '1' seconds after "
            "receiving 'SIGINT', escalating to 'SIGTERM'") in output
    assert ("[ERROR] [no_sigterm-2]: process[no_sigterm-2] failed to terminate '2.0' seconds "
            "after receiving 'SIGTERM', escalating to 'SIGKILL'") in output
    assert "[INFO] [no_sigterm-2]: sending signal 'SIGKILL' to process[no_sigterm-2]" in output
    assert 'escalating' not in ''.join(line for line in launch.lines if 'sleep-3' in line)


def test_children_do_not_outlive_a_killed_launch(ros2_process, chatter_env):
    launch = ros2_process('launch', TWO_NODES, env=chatter_env)
    children = wait_for_children(launch, 2)
    launch.wait_for_line(r'\[talker-1\].*Publishing')
    launch.popen.kill()
    launch.wait(timeout=10)
    wait_gone(children, timeout=10)


FAKE_LAUNCH = '''
import sys

from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, ExecuteProcess, IncludeLaunchDescription,
                            LogInfo)
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('greeting', default_value='hello',
                              description='What to say', choices=['hello', 'bye']),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution(
                [FindPackageShare('fake_pkg'), 'launch', 'inner.launch.py'])),
            launch_arguments={'word': LaunchConfiguration('greeting')}.items()),
    ])
'''

INNER_LAUNCH = '''
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, LogInfo
from launch.substitutions import LaunchConfiguration


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('word'),
        LogInfo(msg=['inner says ', LaunchConfiguration('word')]),
        ExecuteProcess(cmd=['echo', LaunchConfiguration('word')], output='screen'),
    ])
'''


def fake_package_with_launch_files(tmp_path):
    return make_fake_package(tmp_path, 'fake_pkg', share_files={
        'launch/outer.launch.py': FAKE_LAUNCH, 'launch/inner.launch.py': INNER_LAUNCH})


def test_launch_from_a_package_share_with_include_and_arguments(tmp_path):
    env = prefix_env(fake_package_with_launch_files(tmp_path))
    result = run_ros2('launch', 'fake_pkg', 'outer.launch.py', 'greeting:=bye', env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    assert '[INFO] [launch.user]: inner says bye' in lines
    assert '[echo-1] bye' in lines
    assert any(line.startswith('[INFO] [echo-1]: process has finished cleanly [pid ')
               for line in lines)


def test_invalid_choice_and_show_args(tmp_path):
    env = prefix_env(fake_package_with_launch_files(tmp_path))
    result = run_ros2('launch', 'fake_pkg', 'outer.launch.py', 'greeting:=hi', env=env)
    assert result.returncode == 1
    assert ('Argument "greeting" provided value "hi" is not valid. Valid options are: '
            "['hello', 'bye']") in result.stdout
    shown = run_ros2('launch', 'fake_pkg', 'outer.launch.py', '--show-args', env=env)
    assert shown.returncode == 0
    assert shown.stdout.splitlines() == [
        "Arguments (pass arguments as '<name>:=<value>'):", '', "    'greeting':",
        "        What to say. Valid choices are: ['hello', 'bye']", "        (default: 'hello')"]


@pytest.mark.parametrize('argument, words', [('pattern:=superformula:m=0,n1=1', 'm=0 is outside'),
                                             ('rate:=1e-300', 'rate must be in'),
                                             ('tau:=abc', 'is not a float')])
def test_bad_sim_launch_arguments_are_one_line_before_any_process(argument, words):
    from test_cli_support import run_ros2
    proc = run_ros2('launch', 'rlp_sim_pkg', 'sim.launch.py', argument)
    out = proc.stdout + proc.stderr
    errors = [line for line in out.splitlines() if '[ERROR]' in line]
    assert proc.returncode != 0 and len(errors) == 1 and words in errors[0], out
    assert 'sim_node-1' not in out and 'Traceback' not in out       # nothing was started
