"""`ros2 param list|get|set` against a node started with `ros2 run`, across processes."""
from test_cli_support import run_ros2


def test_param_list_get_and_set_on_a_running_node(ros2_process, chatter_env):
    talker = ros2_process('run', 'chatter', 'talker', '--ros-args',
                          '-r', '__node:=param_talker', '-p', 'rate:=2.0', env=chatter_env)
    talker.wait_for_line('Publishing')

    listed = run_ros2('param', 'list', '/param_talker')
    assert listed.returncode == 0, listed.stderr
    # rate, and the two every Jazzy node declares
    assert listed.stdout.splitlines() == [
        '  rate', '  start_type_description_service', '  use_sim_time']

    got = run_ros2('param', 'get', '/param_talker', 'rate')
    assert got.stdout.strip() == 'Double value is: 2.0'

    changed = run_ros2('param', 'set', '/param_talker', 'rate', '4.0')
    assert changed.stdout.strip() == 'Set parameter successful'
    assert run_ros2('param', 'get', '/param_talker', 'rate').stdout.strip() == \
        'Double value is: 4.0'

    refused = run_ros2('param', 'set', '/param_talker', 'rate', 'fast')
    assert refused.returncode == 1
    assert refused.stderr.strip().startswith('Setting parameter failed: Wrong parameter type')


def test_param_get_of_a_missing_node_is_a_one_line_error():
    result = run_ros2('param', 'get', '/no_such_node', 'rate')
    assert result.returncode == 1
    assert result.stderr.strip() == 'Node not found: /no_such_node'
