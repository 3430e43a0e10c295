"""Graph verbs against live nodes: topic echo/list/info/hz/pub, node list, service list/call.

The test's own nodes live in an isolated Context; the ros2 commands are separate processes,
so everything here crosses a process boundary over DDS.
"""
import re
import signal
import time
import uuid

import pytest
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import String
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until
from test_cli_support import run_ros2


def unique(name):
    return f'/{name}_{uuid.uuid4().hex[:8]}'


def spin_until_output(executor, proc, pattern, timeout=20.0, every=None):
    """Spin the test's nodes (calling `every()` now and then) until proc prints `pattern`."""
    regex = re.compile(pattern)
    deadline = time.monotonic() + timeout
    last_call = 0.0
    while not any(regex.search(line) for line in list(proc.lines)):
        if time.monotonic() > deadline:
            pytest.fail(f'no {pattern!r} within {timeout} s; output:\n{proc.output}')
        if every is not None and time.monotonic() - last_call > 0.1:
            every()
            last_call = time.monotonic()
        executor.spin_once(timeout_sec=0.02)


def run_ros2_until(executor, accept, *args, timeout=20.0):
    """`ros2 ARGS` again until accept(result): each run is a new participant, which may print
    before discovery has reached the test's entities on a loaded machine."""
    deadline = time.monotonic() + timeout
    while True:
        result = run_ros2(*args)
        if accept(result):
            return result
        assert time.monotonic() < deadline, result.stdout + result.stderr
        executor.spin_once(timeout_sec=0.05)


@pytest.fixture
def test_node(executor):
    node = Node('cli_graph_test', context=executor.context)
    executor.add_node(node)
    return node


def test_topic_echo_once_prints_a_test_publishers_message(executor, test_node, ros2_process):
    topic = unique('echo')
    publisher = test_node.create_publisher(String, topic, 10)
    echo = ros2_process('topic', 'echo', topic, '--once')
    spin_until_output(executor, echo, r'^---$', every=lambda: publisher.publish(
        String(data='hello from the test')))
    assert echo.wait(timeout=10) == 0
    lines = [line for line in echo.lines if not line.startswith('WARNING: topic')]
    assert lines == ['data: hello from the test', '---']


def test_topic_echo_with_type_and_qos_options(executor, test_node, ros2_process):
    topic = unique('echo_typed')
    publisher = test_node.create_publisher(String, topic, 10)
    echo = ros2_process('topic', 'echo', topic, 'std_msgs/msg/String', '--once',
                        '--qos-reliability', 'reliable', '--qos-depth', '5')
    spin_until_output(executor, echo, r'^---$',
                      every=lambda: publisher.publish(String(data='typed')))
    assert echo.wait(timeout=10) == 0
    assert echo.lines[-2:] == ['data: typed', '---']


def test_topic_echo_adapts_to_a_best_effort_publisher(executor, test_node, ros2_process):
    # A reliable reader would never match a best-effort writer; echo picks the QoS that does.
    topic = unique('echo_sensor')
    publisher = test_node.create_publisher(String, topic, qos_profile_sensor_data)
    echo = ros2_process('topic', 'echo', topic, '--once')
    spin_until_output(executor, echo, r'^---$',
                      every=lambda: publisher.publish(String(data='best effort')))
    assert echo.wait(timeout=10) == 0
    assert echo.lines[-2:] == ['data: best effort', '---']


def test_topic_list_and_info_show_a_test_publisher(executor, test_node):
    topic = unique('listed')
    test_node.create_publisher(String, topic, 10)
    result = run_ros2_until(executor, lambda r: f'{topic} [std_msgs/msg/String]' in r.stdout.splitlines(),
                            'topic', 'list', '-t')
    assert result.returncode == 0
    info = run_ros2_until(executor, lambda r: 'Publisher count: 1' in r.stdout, 'topic', 'info', topic)
    assert info.stdout.splitlines()[:3] == [
        'Type: std_msgs/msg/String', 'Publisher count: 1', 'Subscription count: 0']
    verbose = run_ros2_until(executor, lambda r: 'Endpoint type: PUBLISHER' in r.stdout,
                             'topic', 'info', '-v', topic).stdout
    assert 'Reliability: RELIABLE' in verbose
    unknown = run_ros2('topic', 'info', '/no_such_topic_here')
    assert (unknown.returncode, unknown.stderr.strip()) == (
        1, "Unknown topic '/no_such_topic_here'")


def test_node_list_shows_a_talker_started_with_ros2_run(ros2_process, chatter_env):
    talker = ros2_process('run', 'chatter', 'talker', '--ros-args', '-r',
                          '__node:=cli_listed_talker', env=chatter_env)
    talker.wait_for_line('Publishing')
    deadline = time.monotonic() + 20
    while True:
        result = run_ros2('node', 'list')
        if '/cli_listed_talker' in result.stdout.splitlines():
            break
        assert time.monotonic() < deadline, result.stdout + result.stderr
    assert result.returncode == 0
    assert not any(line.startswith('/_') for line in result.stdout.splitlines())


def test_topic_pub_once_is_heard_by_a_test_subscription(executor, test_node, ros2_process):
    topic = unique('pub')
    heard = []
    test_node.create_subscription(String, topic, lambda m: heard.append(m.data), 10)
    pub = ros2_process('topic', 'pub', '--once', topic, 'std_msgs/msg/String', 'data: hi')
    spin_until(executor, lambda: heard, timeout=20)
    assert pub.wait(timeout=10) == 0
    assert heard == ['hi']
    assert 'publisher: beginning loop' in pub.lines
    assert "publishing #1: std_msgs.msg.String(data='hi')" in pub.lines


def test_topic_pub_at_a_rate_for_a_number_of_times(executor, test_node, ros2_process):
    topic = unique('pub_times')
    heard = []
    test_node.create_subscription(String, topic, lambda m: heard.append(m.data), 10)
    pub = ros2_process('topic', 'pub', topic, 'std_msgs/msg/String', '{data: tick}',
                       '--rate', '20', '--times', '3')
    spin_until(executor, lambda: len(heard) == 3, timeout=20)
    assert pub.wait(timeout=10) == 0
    assert [line for line in pub.lines if line.startswith('publishing #')] == [
        f"publishing #{i}: std_msgs.msg.String(data='tick')" for i in (1, 2, 3)]


def test_topic_pub_rejects_values_that_are_not_a_mapping():
    result = run_ros2('topic', 'pub', '/x', 'std_msgs/msg/String', '[1, 2]')
    assert (result.returncode, result.stderr.strip()) == (
        1, 'The passed value needs to be a dictionary in YAML format')
    result = run_ros2('topic', 'pub', '/x', 'std_msgs/msg/NoSuchType', '{}')
    assert (result.returncode, result.stderr.strip()) == (1, 'The passed message type is invalid')


def test_topic_hz_reports_the_talker_rate(ros2_process, chatter_env):
    talker = ros2_process('run', 'chatter', 'talker', '--ros-args', '-p', 'rate:=10.0',
                          '-r', '__node:=hz_talker', env=chatter_env)
    talker.wait_for_line('Publishing')
    hz = ros2_process('topic', 'hz', '/chatter')
    rate_line = hz.wait_for_line(r'^average rate: ', timeout=20)
    index = hz.lines.index(rate_line)
    stats = hz.wait_for_line(r'^\tmin: ', timeout=5, start=index)
    assert re.fullmatch(r'\tmin: \d+\.\d{3}s max: \d+\.\d{3}s std dev: \d+\.\d{5}s window: \d+',
                        stats), stats
    # the rate itself is the window's arithmetic (test_cli_topic_hz.py); here only that the live
    # messages reached it, since a loaded machine may run the talker's timer late
    assert float(rate_line.split(':')[1]) > 0, rate_line
    assert int(stats.rsplit(' ', 1)[1]) >= 1, stats
    hz.send_signal(signal.SIGINT)
    assert hz.wait(timeout=10) == 0


def test_service_list_and_call_against_a_test_service(executor, test_node, ros2_process):
    name = unique('trigger')
    calls = []

    def on_trigger(request, response):
        calls.append(request)
        response.success = True
        response.message = 'ok'
        return response

    test_node.create_service(Trigger, name, on_trigger)
    call = ros2_process('service', 'call', name, 'std_srvs/srv/Trigger')
    spin_until_output(executor, call, r'^response:$')
    spin_until(executor, lambda: call.popen.poll() is not None, timeout=10)
    assert call.wait(timeout=5) == 0
    lines = [line for line in call.lines if line != 'waiting for service to become available...']
    assert lines == [
        'requester: making request: std_srvs.srv.Trigger_Request()', '',
        'response:', "std_srvs.srv.Trigger_Response(success=True, message='ok')", '']
    assert len(calls) == 1
    listed = run_ros2_until(executor, lambda r: f'{name} [std_srvs/srv/Trigger]' in r.stdout.splitlines(),
                            'service', 'list', '-t')
    assert listed.returncode == 0


def test_service_call_with_an_invalid_type():
    result = run_ros2('service', 'call', '/x', 'std_srvs/srv/NoSuchService')
    assert (result.returncode, result.stderr.strip()) == (1, 'The passed service type is invalid')


def test_interface_show_prints_the_definition():
    result = run_ros2('interface', 'show', 'std_msgs/msg/String')
    assert result.returncode == 0
    assert 'string data' in result.stdout.splitlines()
    nested = run_ros2('interface', 'show', 'geometry_msgs/msg/PointStamped').stdout.splitlines()
    assert '\tbuiltin_interfaces/Time stamp' in nested or '\t\tint32 sec' in nested, nested
