"""The ros2 command line: argument errors exit 2 with a one-line error; lookups fail as in ROS 2."""
import pytest

from test_cli_support import make_fake_package, prefix_env, run_ros2


def assert_usage_error(result):
    assert result.returncode == 2, result
    assert 'Traceback' not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith('ros2') and ': error: ' in last, result.stderr


@pytest.mark.parametrize('argv', [
    ['bogus-command'],
    ['run'],
    ['run', 'rlp_sim_pkg'],
    ['topic', 'echo'],
    ['topic', 'pub', '/chatter'],
    ['topic', 'pub', '/chatter', 'std_msgs/msg/String', 'data: x', '--rate', 'fast'],
    ['topic', 'pub', '/chatter', 'std_msgs/msg/String', '--once', '--times', '3'],
    ['topic', 'echo', '/chatter', '--qos-reliability', 'sometimes'],
    ['topic', 'hz'],
    ['service', 'call', '/trigger'],
    ['pkg', 'prefix'],
    ['launch', '--no-such-option', 'x.launch.py'],
    ['node', 'list', '--bogus'],
])
def test_malformed_command_lines_exit_2(argv):
    assert_usage_error(run_ros2(*argv))


def test_malformed_launch_argument_exits_2(tmp_path):
    launch_file = tmp_path / 'empty.launch.py'
    launch_file.write_text('from launch import LaunchDescription\n'
                           'def generate_launch_description():\n'
                           '    return LaunchDescription([])\n')
    result = run_ros2('launch', str(launch_file), 'rate=5')
    assert_usage_error(result)
    assert "malformed launch argument 'rate=5'" in result.stderr


def test_run_unknown_package_and_executable():
    result = run_ros2('run', 'no_such_pkg', 'talker')
    assert (result.returncode, result.stderr.strip()) == (1, "Package 'no_such_pkg' not found")
    result = run_ros2('run', 'rlp_sim_pkg', 'no_such_exe')
    assert (result.returncode, result.stderr.strip()) == (1, 'No executable found')


def test_pkg_prefix_list_and_executables(tmp_path):
    prefix = make_fake_package(tmp_path, 'fake_pkg', executables={'tool': '#!/bin/sh\n'})
    env = prefix_env(prefix)
    result = run_ros2('pkg', 'prefix', 'fake_pkg', env=env)
    assert (result.returncode, result.stdout) == (0, f'{tmp_path}\n')
    result = run_ros2('pkg', 'prefix', '--share', 'fake_pkg', env=env)
    assert result.stdout == f'{tmp_path}/share/fake_pkg\n'
    result = run_ros2('pkg', 'prefix', 'no_such_pkg', env=env)
    assert (result.returncode, result.stderr.strip()) == (1, 'Package not found')
    listed = run_ros2('pkg', 'list', env=env).stdout.splitlines()
    assert 'fake_pkg' in listed and 'rlp_sim_pkg' in listed and listed == sorted(listed)
    result = run_ros2('pkg', 'executables', 'fake_pkg', env=env)
    assert result.stdout == 'fake_pkg tool\n'
    result = run_ros2('pkg', 'executables', '--full-path', 'fake_pkg', env=env)
    assert result.stdout == f'{tmp_path}/lib/fake_pkg/tool\n'
    assert 'rlp_sim_pkg sim_node' in run_ros2('pkg', 'executables').stdout.splitlines()


def test_launch_lookup_errors(tmp_path):
    result = run_ros2('launch', 'no_such_pkg', 'x.launch.py')
    assert result.returncode == 1
    assert result.stderr.startswith("Package 'no_such_pkg' not found")
    result = run_ros2('launch', 'rlp_sim_pkg', 'missing.launch.py')
    assert result.returncode == 1
    assert "file 'missing.launch.py' was not found in the share directory of package " \
           "'rlp_sim_pkg'" in result.stderr
    result = run_ros2('launch', str(tmp_path / 'missing.launch.py'))
    assert result.returncode == 1 and 'does not exist' in result.stderr
