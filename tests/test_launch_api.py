"""The launch / launch_ros Python API in-process: substitutions, arguments, Node's command line."""
import json
import os
import sys

import pytest
import yaml

from test_cli_support import make_fake_package, python_script
from launch import LaunchContext, LaunchDescription, LaunchService
from launch.actions import (
    DeclareLaunchArgument, ExecuteProcess, GroupAction, LogInfo, SetLaunchConfiguration,
    Shutdown, TimerAction)
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import (
    EnvironmentVariable, LaunchConfiguration, PathJoinSubstitution, PythonExpression,
    SubstitutionFailure, TextSubstitution)
from launch_ros.actions import Node, PushRosNamespace
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def perform(substitution, **configurations):
    context = LaunchContext()
    context.launch_configurations.update(configurations)
    return substitution.perform(context)


def test_substitutions():
    assert perform(TextSubstitution(text='a')) == 'a'
    assert perform(LaunchConfiguration('x'), x='1') == '1'
    assert perform(LaunchConfiguration('x', default='d')) == 'd'
    with pytest.raises(SubstitutionFailure, match="launch configuration 'y' does not exist"):
        perform(LaunchConfiguration('y'))
    assert perform(PathJoinSubstitution(['/a', LaunchConfiguration('x'), 'c']), x='b') == '/a/b/c'
    assert perform(PythonExpression(['2 * ', LaunchConfiguration('x')]), x='3') == '6'
    assert perform(EnvironmentVariable('NO_SUCH_VAR_X', default_value='z')) == 'z'
    share = perform(FindPackageShare('rlp_sim_pkg'))
    assert os.path.isfile(os.path.join(share, 'package.xml'))


def run_launch(entities, argv=()):
    service = LaunchService(argv=list(argv))
    service.include_launch_description(LaunchDescription(entities))
    return service.run()


def test_arguments_defaults_choices_and_conditions(capsys):
    rc = run_launch([
        DeclareLaunchArgument('mode', default_value='fast', choices=['fast', 'slow']),
        SetLaunchConfiguration('flag', 'true'),
        LogInfo(msg=['mode=', LaunchConfiguration('mode')]),
        LogInfo(msg='shown', condition=IfCondition(LaunchConfiguration('flag'))),
        LogInfo(msg='hidden', condition=UnlessCondition(LaunchConfiguration('flag'))),
        GroupAction([SetLaunchConfiguration('mode', 'inside'),
                     LogInfo(msg=['group: ', LaunchConfiguration('mode')])]),
        LogInfo(msg=['after group: ', LaunchConfiguration('mode')]),
    ])
    out = capsys.readouterr().out.splitlines()
    assert rc == 0
    assert [line for line in out if 'launch.user' in line] == [
        '[INFO] [launch.user]: mode=fast', '[INFO] [launch.user]: shown',
        '[INFO] [launch.user]: group: inside', '[INFO] [launch.user]: after group: fast']


def test_a_bad_launch_argument_ends_the_launch_with_an_error(capsys):
    service = LaunchService()
    service.context.launch_configurations['mode'] = 'medium'
    service.include_launch_description(LaunchDescription([
        DeclareLaunchArgument('mode', default_value='fast', choices=['fast', 'slow'])]))
    assert service.run() == 1
    assert 'Argument "mode" provided value "medium" is not valid' in capsys.readouterr().out
    assert run_launch([DeclareLaunchArgument('needed')]) == 1
    assert 'Required launch argument "needed"' in capsys.readouterr().out


@pytest.fixture
def show_args_package(tmp_path, monkeypatch):
    """fake_pkg/show_args prints its argv and the content of every --params-file as JSON."""
    make_fake_package(tmp_path, 'fake_pkg', executables={'show_args': python_script('''
        import json, sys, yaml
        argv = sys.argv[1:]
        files = [yaml.safe_load(open(argv[i + 1])) for i, a in enumerate(argv)
                 if a == '--params-file']
        print(json.dumps({'argv': argv, 'files': files}))
        ''')})
    monkeypatch.setenv('AMENT_PREFIX_PATH',
                       os.pathsep.join([str(tmp_path), os.environ.get('AMENT_PREFIX_PATH', '')]))
    return tmp_path


def shown_args(out, label):
    line = next(line for line in out.splitlines() if line.startswith(f'[{label}] {{'))
    return json.loads(line.split(' ', 1)[1])


def test_node_command_line_is_built_as_ros2_builds_it(show_args_package, tmp_path, capsys):
    params_file = tmp_path / 'params.yaml'
    params_file.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'from_file': 1}}}))
    rc = run_launch([
        DeclareLaunchArgument('rate', default_value='7.5'),
        PushRosNamespace('robot'),
        Node(package='fake_pkg', executable='show_args', name='shower', namespace='arm',
             arguments=['positional'],
             parameters=[{'rate': LaunchConfiguration('rate'), 'nested': {'gain': 2},
                          'label': ParameterValue('12', value_type=str), 'on': True},
                         str(params_file)],
             remappings=[('chatter', '/other'), ('in', 'out')], output='screen'),
    ])
    assert rc == 0
    shown = shown_args(capsys.readouterr().out, 'show_args-1')
    argv = shown['argv']
    generated = argv[argv.index('--params-file') + 1]
    assert argv == [
        'positional', '--ros-args', '-r', '__node:=shower', '-r', '__ns:=/robot/arm',
        '--params-file', generated, '--params-file', str(params_file),
        '-r', 'chatter:=/other', '-r', 'in:=out']
    assert shown['files'][0] == {'/**': {'ros__parameters': {
        'rate': 7.5, 'nested.gain': 2, 'label': '12', 'on': True}}}
    assert not os.path.exists(generated), 'generated parameter files are removed at the end'


def test_execute_process_output_and_exit_codes(capsys):
    rc = run_launch([
        ExecuteProcess(cmd=[sys.executable, '-c', 'import sys; print("out"); '
                            'print("err", file=sys.stderr); sys.exit(4)'],
                       name='mixed', output='screen'),
        ExecuteProcess(cmd=['echo', 'quiet'], output='log'),
    ])
    out = capsys.readouterr().out.splitlines()
    assert rc == 0  # a process that fails does not fail the launch, as in ROS 2
    assert '[mixed-1] out' in out and '[mixed-1] err' in out
    assert '[echo-2] quiet' not in out  # output='log' keeps stdout in the log file only
    died = [line for line in out if 'process has died' in line]
    assert died and died[0].startswith('[ERROR] [mixed-1]: process has died [pid ')
    assert 'exit code 4' in died[0]


def test_respawn_until_a_timer_shuts_the_launch_down(capsys):
    rc = run_launch([
        ExecuteProcess(cmd=['echo', 'again'], output='screen', respawn=True, respawn_delay=0.1),
        TimerAction(period=1.5, actions=[Shutdown(reason='test over')]),
    ])
    out = capsys.readouterr().out.splitlines()
    assert rc == 0
    # The same process name is kept across respawns, as in ROS 2.
    assert out.count('[echo-1] again') >= 3, out
