"""The underlay's rclpy: pub/sub, QoS, parameters, timers, services and executors, in-process.

Every test runs in its own Context (its own DDS participant) and waits with deadlines.
"""
import hashlib
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.exceptions import (InvalidParameterTypeException, ParameterAlreadyDeclaredException,
                              ParameterNotDeclaredException)
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import Image
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool, Trigger

from rclpy_helpers import spin_for, spin_until


def make_nodes(context, executor, *names, **kwargs):
    nodes = [Node(name, context=context, **kwargs) for name in names]
    for node in nodes:
        executor.add_node(node)
    return nodes


def test_publish_subscribe_between_two_nodes(context, executor):
    talker, listener = make_nodes(context, executor, 'talker', 'listener')
    received = []
    listener.create_subscription(String, 'chatter', lambda m: received.append(m.data), 10)
    pub = talker.create_publisher(String, 'chatter', 10)
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    for i in range(5):
        pub.publish(String(data=f'hello {i}'))
    spin_until(executor, lambda: len(received) == 5)
    assert received == [f'hello {i}' for i in range(5)]
    assert talker.count_subscribers('chatter') == 1
    assert listener.count_publishers('/chatter') == 1


def test_subscription_callback_may_take_message_info(context, executor):
    talker, listener = make_nodes(context, executor, 'talker', 'listener')
    infos = []
    listener.create_subscription(Float64, 'x', lambda m, info: infos.append((m.data, info)), 10)
    pub = talker.create_publisher(Float64, 'x', 10)
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    pub.publish(Float64(data=2.5))
    spin_until(executor, lambda: infos)
    assert infos[0][0] == 2.5
    assert infos[0][1]['source_timestamp'] > 0


def test_best_effort_publisher_does_not_reach_reliable_subscription(context, executor):
    talker, listener = make_nodes(context, executor, 'talker', 'listener')
    reliable, best_effort = [], []
    listener.create_subscription(String, 'qos', lambda m: reliable.append(m), QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    listener.create_subscription(String, 'qos', lambda m: best_effort.append(m),
                                 qos_profile_sensor_data)
    pub = talker.create_publisher(String, 'qos', qos_profile_sensor_data)
    # Both subscriptions are discovered, but only the best-effort one matches (DDS rule).
    spin_until(executor, lambda: talker.count_subscribers('qos') == 2
               and pub.get_subscription_count() == 1)
    pub.publish(String(data='x'))
    spin_until(executor, lambda: best_effort)
    spin_for(executor, 0.3)
    assert reliable == []


def test_transient_local_subscription_gets_history(context, executor):
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    talker, listener = make_nodes(context, executor, 'talker', 'listener')
    pub = talker.create_publisher(String, 'latched', latched)
    pub.publish(String(data='before'))
    received = []
    listener.create_subscription(String, 'latched', lambda m: received.append(m.data), latched)
    spin_until(executor, lambda: received == ['before'])


def test_publishing_the_wrong_type_raises_type_error(context, executor):
    (node,) = make_nodes(context, executor, 'talker')
    pub = node.create_publisher(String, 'chatter', 10)
    with pytest.raises(TypeError):
        pub.publish(Float64(data=1.0))
    with pytest.raises(TypeError):
        pub.publish('not a message')
    with pytest.raises(TypeError):
        node.create_publisher(str, 'chatter', 10)


def test_parameters_from_ros_args_and_overrides(context):
    node = Node('camera', context=context, cli_args=[
        '--ros-args', '-p', 'rate:=20.0', '-p', 'name:=front', '-p', 'size:=[96, 96]',
        '-p', 'other_node:rate:=1.0', '-p', 'enabled:=true'])
    assert node.declare_parameter('rate', 10.0).value == 20.0
    assert node.declare_parameter('name', 'x').value == 'front'
    assert node.declare_parameter('size', [1, 1]).value == [96, 96]
    assert node.declare_parameter('enabled', False).value is True
    assert node.declare_parameter('untouched', 7).value == 7
    assert node.get_parameter('rate').type_ == Parameter.Type.DOUBLE
    with pytest.raises(ParameterAlreadyDeclaredException):
        node.declare_parameter('rate', 1.0)
    with pytest.raises(ParameterNotDeclaredException):
        node.get_parameter('missing')
    node.destroy_node()


def test_integer_override_of_a_double_parameter_is_refused_as_in_rclpy(context):
    node = Node('n', context=context, cli_args=['--ros-args', '-p', 'rate:=20'])
    with pytest.raises(InvalidParameterTypeException):
        node.declare_parameter('rate', 10.0)
    node.destroy_node()


def test_parameters_from_a_yaml_file(context, tmp_path):
    params = tmp_path / 'params.yaml'
    params.write_text(
        '/**:\n  ros__parameters:\n    shared: 1\n'
        'sim_node:\n  ros__parameters:\n    pattern: lemniscate\n    world:\n      tau: 0.5\n'
        '/other:\n  ros__parameters:\n    pattern: circle\n')
    node = Node('sim_node', context=context, cli_args=['--ros-args', '--params-file', str(params)])
    assert node.declare_parameter('pattern', 'circle').value == 'lemniscate'
    assert node.declare_parameter('world.tau', 0.0).value == 0.5
    assert node.declare_parameter('shared', 0).value == 1
    node.destroy_node()


def test_set_parameters_runs_callbacks_and_enforces_types(context):
    node = Node('n', context=context)
    node.declare_parameter('tau', 0.0)
    seen = []

    def validate(params):
        seen.extend(p.name for p in params)
        bad = [p for p in params if p.name == 'tau' and not 0.0 <= p.value <= 1.0]
        return SetParametersResult(successful=not bad, reason='tau must be in [0, 1]' if bad else '')

    node.add_on_set_parameters_callback(validate)
    ok, too_big, wrong_type = node.set_parameters([
        Parameter('tau', value=0.5), Parameter('tau', value=2.0), Parameter('tau', value='x')])
    assert ok.successful and not too_big.successful and not wrong_type.successful
    assert too_big.reason == 'tau must be in [0, 1]'
    assert 'type' in wrong_type.reason
    assert node.get_parameter('tau').value == 0.5
    assert seen == ['tau', 'tau']
    node.destroy_node()


def test_remapping_and_namespace_from_ros_args(context, executor):
    (node,) = make_nodes(context, executor, 'talker', cli_args=[
        '--ros-args', '-r', '__node:=renamed', '-r', '__ns:=/robot', '-r', 'chatter:=talk'])
    assert node.get_name() == 'renamed'
    assert node.get_namespace() == '/robot'
    pub = node.create_publisher(String, 'chatter', 10)
    assert pub.topic_name == '/robot/talk'
    assert node.resolve_topic_name('~/private') == '/robot/renamed/private'
    spin_until(executor, lambda: ('renamed', '/robot') in node.get_node_names_and_namespaces())


def test_timer_fires_repeatedly_and_stops_when_cancelled(context, executor):
    (node,) = make_nodes(context, executor, 'timer_node')
    ticks = []
    timer = node.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    spin_until(executor, lambda: len(ticks) >= 5)
    timer.cancel()
    count = len(ticks)
    spin_for(executor, 0.1)
    assert len(ticks) == count
    assert timer.is_canceled()


def test_a_slow_subscription_does_not_starve_a_timer(context, executor):
    talker, listener = make_nodes(context, executor, 'talker', 'listener')
    keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL)
    handled, ticks = [], []

    def slow(msg):
        handled.append(msg.data)
        time.sleep(0.005)   # a callback that takes real time
    listener.create_subscription(String, 'flood', slow, keep_all)
    pub = talker.create_publisher(String, 'flood', keep_all)
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    for i in range(200):
        pub.publish(String(data=str(i)))
    talker.create_timer(0.001, lambda: ticks.append(len(handled)))
    spin_until(executor, lambda: len(ticks) >= 3, timeout=20)
    assert ticks[2] < 200   # the timer ran while the backlog was still being worked off


def test_service_round_trip(context, executor):
    server, caller = make_nodes(context, executor, 'server', 'caller', namespace='ns')
    server.create_service(SetBool, 'enable', lambda req, resp: _answer(req, resp))
    client = caller.create_client(SetBool, 'enable')
    assert client.service_name == '/ns/enable'
    assert client.wait_for_service(timeout_sec=10)
    future = client.call_async(SetBool.Request(data=True))
    executor.spin_until_future_complete(future, timeout_sec=10)
    assert future.done()
    assert future.result().success is True and future.result().message == 'enabled'
    assert ('/ns/enable', ['std_srvs/srv/SetBool']) in caller.get_service_names_and_types()


def _answer(request, response):
    response.success = request.data
    response.message = 'enabled' if request.data else 'disabled'
    return response


def test_blocking_call_with_a_multi_threaded_executor(context):
    server = Node('server', context=context)
    caller = Node('caller', context=context)
    server.create_service(Trigger, 'trigger', lambda req, resp: Trigger.Response(
        success=True, message='ok'))
    client = caller.create_client(Trigger, 'trigger')
    executor = MultiThreadedExecutor(context=context)
    executor.add_node(server)
    executor.add_node(caller)
    spinner = threading.Thread(target=_spin_quietly, args=(executor,), daemon=True)
    spinner.start()
    assert client.wait_for_service(timeout_sec=10)
    response = client.call(Trigger.Request(), timeout_sec=10)
    assert response.success and response.message == 'ok'
    context.try_shutdown()
    spinner.join(timeout=10)
    assert not spinner.is_alive()


def _spin_quietly(executor):
    try:
        executor.spin()
    except Exception:
        pass


def test_reentrant_callbacks_overlap_in_the_multi_threaded_executor(context):
    node = Node('parallel', context=context)
    group = ReentrantCallbackGroup()
    inside, overlap = [0], [False]
    lock = threading.Lock()
    both_in = threading.Barrier(2, timeout=10)

    def work():
        with lock:
            inside[0] += 1
        try:
            both_in.wait()
            overlap[0] = True
        except threading.BrokenBarrierError:
            pass
    timers = [node.create_timer(0.01, work, callback_group=group) for _ in range(2)]
    executor = MultiThreadedExecutor(num_threads=2, context=context)
    executor.add_node(node)
    deadline = time.monotonic() + 10
    while not overlap[0] and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    for t in timers:
        t.cancel()
    executor.shutdown()
    assert overlap[0]


def test_images_arrive_byte_identical(context, executor):
    talker, listener = make_nodes(context, executor, 'camera', 'viewer')
    digests = []
    listener.create_subscription(
        Image, 'image', lambda m: digests.append((m.height, m.width, m.encoding,
                                                 hashlib.sha256(bytes(m.data)).hexdigest())),
        QoSProfile(history=HistoryPolicy.KEEP_ALL))
    pub = talker.create_publisher(Image, 'image', QoSProfile(history=HistoryPolicy.KEEP_ALL))
    spin_until(executor, lambda: pub.get_subscription_count() == 1)
    rng = np.random.default_rng(0)
    sent = []
    for _ in range(100):
        frame = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
        pub.publish(Image(height=480, width=640, encoding='rgb8', step=640 * 3, data=frame))
        sent.append((480, 640, 'rgb8', hashlib.sha256(frame.tobytes()).hexdigest()))
    spin_until(executor, lambda: len(digests) == 100, timeout=60)
    assert digests == sent


def test_with_init_form_shuts_down(monkeypatch):
    ctx = Context()
    with rclpy.init(context=ctx, args=[]):
        assert rclpy.ok(context=ctx)
        node = Node('scoped', context=ctx)
        assert node.get_fully_qualified_name() == '/scoped'
    assert not rclpy.ok(context=ctx)


def test_spin_until_future_complete_honours_its_timeout(context, executor):
    from rclpy.task import Future
    make_nodes(context, executor, 'waiter')
    future = Future()
    start = time.monotonic()
    executor.spin_until_future_complete(future, timeout_sec=0.2)
    assert not future.done()
    assert time.monotonic() - start >= 0.2


def test_malformed_ros_args_exit_with_code_2_and_one_line():
    code = ('import rclpy\n'
            'rclpy.init(args=["node", "--ros-args", "-p", "no_value_here"])\n')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and 'no_value_here' in lines[0]
    assert 'Traceback' not in result.stderr


def test_destroyed_publisher_leaves_the_graph(context, executor):
    talker, listener = make_nodes(context, executor, 'talker', 'listener')
    pub = talker.create_publisher(String, 'short_lived', 10)
    spin_until(executor, lambda: listener.count_publishers('short_lived') == 1)
    assert talker.destroy_publisher(pub)
    spin_until(executor, lambda: listener.count_publishers('short_lived') == 0)
    assert pub not in talker.publishers


def test_domains_are_isolated():
    contexts = []
    try:
        for domain in (201, 202):
            ctx = Context()
            rclpy.init(context=ctx, args=[], domain_id=domain)
            contexts.append(ctx)
        a = Node('a', context=contexts[0])
        b = Node('b', context=contexts[1])
        same = Node('same', context=contexts[0])
        pub = a.create_publisher(String, 'cross', 10)
        b.create_subscription(String, 'cross', lambda m: None, 10)
        same.create_subscription(String, 'cross', lambda m: None, 10)
        deadline = time.monotonic() + 10
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert contexts[0].get_domain_id() == 201
        assert pub.get_subscription_count() == 1   # only the node in its own domain
        assert ('b', '/') not in a.get_node_names_and_namespaces()
    finally:
        for ctx in contexts:
            ctx.try_shutdown()


def test_discovery_stays_on_loopback_unless_asked(monkeypatch):
    from rlp_underlay import dds
    monkeypatch.delenv('CYCLONEDDS_URI', raising=False)
    monkeypatch.delenv('ROS_AUTOMATIC_DISCOVERY_RANGE', raising=False)
    config = dds.discovery_config()
    assert '<NetworkInterface name="lo"/>' in config
    assert '<AllowMulticast>false</AllowMulticast>' in config
    assert '<Peer address="127.0.0.1"/>' in config
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')
    assert dds.discovery_config() is None          # Cyclone's defaults: the network
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('CYCLONEDDS_URI', 'file:///etc/my_cyclone.xml')
    assert dds.discovery_config() is None          # the user's own file wins
    monkeypatch.setenv('ROS_DOMAIN_ID', '300')
    with pytest.raises(ValueError):
        dds.domain_id_from_env()


def test_project_config_file_matches_the_built_in_default():
    import pathlib
    import re
    from rlp_underlay import dds
    text = (pathlib.Path(__file__).resolve().parents[1] / 'config' / 'cyclonedds.xml').read_text()
    body = re.sub(r'<!--.*?-->|<\?xml.*?\?>|\s+xmlns="[^"]*"', '', text, flags=re.S)
    squash = lambda s: re.sub(r'\s+', '', s).replace('Id="any"', '')  # noqa: E731
    assert squash(body) == squash(dds.LOCALHOST_CONFIG)


SPINNING_NODE = '''
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import String
try:
    with rclpy.init():
        node = Node('spinner')
        node.create_subscription(String, 'x', lambda m: None, 10)
        node.create_timer(0.001, lambda: None)
        print('spinning', flush=True)
        rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
print('clean exit', flush=True)
'''


@pytest.mark.parametrize('signum', ['SIGINT', 'SIGTERM'])
def test_a_spinning_node_exits_cleanly_on_a_signal(signum):
    import signal
    process = subprocess.Popen([sys.executable, '-c', SPINNING_NODE], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == 'spinning'
        process.send_signal(getattr(signal, signum))
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err
    assert 'clean exit' in out
    assert 'Traceback' not in err


def test_node_list_sees_the_nodes_of_every_other_participant():
    contexts, nodes = [], []
    try:
        for i in range(3):
            ctx = Context()
            rclpy.init(context=ctx, args=[])
            contexts.append(ctx)
            nodes.append(Node(f'member_{i}', context=ctx))
        expected = {(f'member_{i}', '/') for i in range(3)}
        deadline = time.monotonic() + 10
        while not expected <= set(nodes[0].get_node_names_and_namespaces()):
            assert time.monotonic() < deadline, nodes[0].get_node_names_and_namespaces()
            time.sleep(0.01)
    finally:
        for ctx in contexts:
            ctx.try_shutdown()


def test_parameters_can_be_read_and_set_through_the_parameter_services(context, executor):
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
    target, caller = make_nodes(context, executor, 'sim_node', 'operator')
    target.declare_parameter('pattern', 'circle')
    target.declare_parameter('tau', 0.0)
    setter = caller.create_client(SetParameters, '/sim_node/set_parameters')
    getter = caller.create_client(GetParameters, '/sim_node/get_parameters')
    lister = caller.create_client(ListParameters, '/sim_node/list_parameters')
    for client in (setter, getter, lister):
        assert client.wait_for_service(timeout_sec=10)

    request = SetParameters.Request(parameters=[
        Parameter('pattern', value='lemniscate').to_parameter_msg(),
        Parameter('tau', value='not a number').to_parameter_msg()])
    future = setter.call_async(request)
    executor.spin_until_future_complete(future, timeout_sec=10)
    ok, refused = future.result().results
    assert ok.successful and not refused.successful
    assert target.get_parameter('pattern').value == 'lemniscate'

    future = getter.call_async(GetParameters.Request(names=['pattern', 'tau']))
    executor.spin_until_future_complete(future, timeout_sec=10)
    values = future.result().values
    assert values[0].string_value == 'lemniscate' and values[1].double_value == 0.0

    future = lister.call_async(ListParameters.Request())
    executor.spin_until_future_complete(future, timeout_sec=10)
    assert {'pattern', 'tau', 'use_sim_time'} <= set(future.result().result.names)
    assert ('/sim_node/set_parameters', ['rcl_interfaces/srv/SetParameters']) in \
        caller.get_service_names_and_types()
