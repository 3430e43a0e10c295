"""`ros2 run`: finds the executable, passes arguments, forwards signals and the exit code."""
import signal

import pytest
from rclpy.node import Node
from std_msgs.msg import String

from rclpy_helpers import spin_until
from test_cli_support import (
    make_fake_package, prefix_env, python_script, run_ros2, wait_gone)


def test_talker_started_with_ros2_run_is_heard(executor, ros2_process, chatter_env):
    heard = []
    node = Node('run_test_listener', context=executor.context)
    node.create_subscription(String, '/chatter', lambda m: heard.append(m.data), 10)
    executor.add_node(node)
    talker = ros2_process('run', 'chatter', 'talker', '--ros-args', '-p', 'rate:=20.0', env=chatter_env)
    spin_until(executor, lambda: len(heard) >= 3, timeout=20)
    assert all(text.startswith('Hello World: ') for text in heard)
    talker.wait_for_line(r'\[talker\]: Publishing: "Hello World: \d+"')


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_to_ros2_run_stops_the_node_cleanly_and_leaves_no_process(ros2_process, chatter_env,
                                                                          signum):
    talker = ros2_process('run', 'chatter', 'talker', env=chatter_env)
    talker.wait_for_line('Publishing')
    children = talker.descendants()
    assert children, 'ros2 run should have started the talker as a child'
    talker.send_signal(signum)
    assert talker.wait(timeout=15) == 0, talker.output   # main() took it as a normal stop
    wait_gone(children, timeout=10)
    assert 'Traceback' not in talker.output


def test_arguments_and_exit_code_are_passed_through(tmp_path):
    make_fake_package(tmp_path, 'fake_pkg', executables={'show': python_script('''
        import sys
        print('args:', sys.argv[1:])
        sys.exit(3)
        ''')})
    result = run_ros2('run', 'fake_pkg', 'show', 'a', '--flag', '--ros-args', '-p', 'x:=1',
                      env=prefix_env(tmp_path))
    assert result.returncode == 3
    assert result.stdout.splitlines() == [
        "args: ['a', '--flag', '--ros-args', '-p', 'x:=1']",
        '[ros2run] Process exited with failure 3']


def test_a_child_killed_by_a_signal_is_reported(tmp_path):
    make_fake_package(tmp_path, 'fake_pkg', executables={'die': python_script('''
        import os, signal
        os.kill(os.getpid(), signal.SIGTERM)
        ''')})
    result = run_ros2('run', 'fake_pkg', 'die', env=prefix_env(tmp_path))
    assert result.returncode == (-signal.SIGTERM) & 0xFF  # ROS 2 exits with the negative code
    assert result.stdout.strip() == '[ros2run] Terminated'


def test_the_node_does_not_outlive_a_killed_ros2_run(ros2_process, chatter_env):
    talker = ros2_process('run', 'chatter', 'talker', env=chatter_env)
    talker.wait_for_line('Publishing')
    children = talker.descendants()
    talker.popen.kill()
    talker.wait(timeout=10)
    wait_gone(children, timeout=10)


def test_prefix_wraps_the_executable(tmp_path):
    make_fake_package(tmp_path, 'fake_pkg', executables={'show': python_script('''
        print('ran')
        ''')})
    result = run_ros2('run', '--prefix', 'env FOO=bar', 'fake_pkg', 'show',
                      env=prefix_env(tmp_path))
    assert (result.returncode, result.stdout) == (0, 'ran\n')
