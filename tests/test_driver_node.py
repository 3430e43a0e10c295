"""driver_node in-process with rclpy against the board emulator over a real pty.

Each test has its own rclpy Context and executor (tests/rclpy_helpers.py); every wait is a
deadline on an observed condition; every process and thread is stopped in a finalizer.
"""
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from rclpy_helpers import spin_until

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'rlp_driver_pkg'))

from rlp_description.qos import EPISODE_QOS  # noqa: E402
from rlp_description.stamps import stamp_ns  # noqa: E402
from rlp_driver_pkg import protocol as P  # noqa: E402
from rlp_driver_pkg.board_link import DOWN, UP  # noqa: E402
from rlp_driver_pkg.driver_node import DriverNode  # noqa: E402
from rlp_driver_pkg.emulator import BoardEmulator  # noqa: E402
from rlp_driver_pkg.fault_proxy import FaultyLine  # noqa: E402
from scripted_board import ScriptedBoard  # noqa: E402

NAMES = ['pan_joint', 'tilt_joint']


@pytest.fixture()
def board(tmp_path):
    emu = BoardEmulator(link=tmp_path / 'ttyRLP').start()
    yield emu
    emu.stop()


class Probe:
    """The rest of the graph: publishes commands, records /joint_states and /diagnostics."""

    def __init__(self, context, executor):
        self.node = Node('probe', context=context)
        executor.add_node(self.node)
        self.executor = executor
        self.joint_states = []
        self.diagnostics = []
        self.node.create_subscription(JointState, '/joint_states', self.joint_states.append, 50)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        self.cmd_pub = self.node.create_publisher(JointState, '/rlp/joint_command', 10)
        self.laser_pub = self.node.create_publisher(Bool, '/rlp/laser', 10)
        self.stamp_offset_s = None      # None: commands unstamped, as `ros2 topic pub` sends them

    def command(self, positions, names=NAMES):
        msg = JointState(name=list(names), position=[float(v) for v in positions])
        if self.stamp_offset_s is not None:
            now = self.node.get_clock().now().nanoseconds
            msg.header.stamp = Time(nanoseconds=now + round(self.stamp_offset_s * 1e9)).to_msg()
        self.cmd_pub.publish(msg)

    def laser(self, on):
        self.laser_pub.publish(Bool(data=on))

    def spin_commanding(self, predicate, timeout, positions, laser=None, period=0.05, names=NAMES):
        """Spins, commanding at 20 Hz as policy_node does, until predicate() or the deadline.
        positions None: no joint command, only /rlp/laser."""
        deadline = time.monotonic() + timeout
        next_send = 0.0
        while not predicate():
            now = time.monotonic()
            if now > deadline:
                pytest.fail(f'condition not reached within {timeout} s')
            if now >= next_send:
                if positions is not None:
                    self.command(positions, names)
                if laser is not None:
                    self.laser(laser)
                next_send = now + period
            self.executor.spin_once(timeout_sec=0.01)


def start_driver(context, executor, port, **params):
    overrides = [Parameter('port', value=str(port)), Parameter('reconnect_min_s', value=0.05),
                 Parameter('reconnect_max_s', value=0.2)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    driver = DriverNode(context=context, parameter_overrides=overrides)
    executor.add_node(driver)
    return driver


def near(values, target, tol=2e-3):
    return len(values) == len(target) and all(abs(a - b) <= tol for a, b in zip(values, target))


def wait_linked(probe, driver):
    spin_until(probe.executor, lambda: driver.board.state == UP and probe.cmd_pub.get_subscription_count() > 0
               and probe.laser_pub.get_subscription_count() > 0, timeout=10.0)


def test_commands_move_the_emulated_joints(context, executor, board):
    probe = Probe(context, executor)
    driver = start_driver(context, executor, board.port)
    wait_linked(probe, driver)
    probe.spin_commanding(lambda: probe.joint_states and near(probe.joint_states[-1].position, [0.3, -0.2])
                          and driver.board.telemetry.laser, 5.0, [0.3, -0.2], laser=True)
    last = probe.joint_states[-1]
    assert list(last.name) == NAMES and len(last.velocity) == 2
    assert last.header.stamp.sec > 0


def test_diagnostics_report_link_versions_and_counters(context, executor, board):
    probe = Probe(context, executor)
    driver = start_driver(context, executor, board.port)
    wait_linked(probe, driver)

    def up_with_values():
        for array in probe.diagnostics:
            values = {kv.key: kv.value for kv in array.status[0].values}
            if values.get('link') == 'up' and 'board_crc_errors' in values:
                return values
        return None

    spin_until(executor, up_with_values, timeout=5.0)
    values = up_with_values()
    assert values['firmware_version'] == '1.1.1' and values['board_protocol_version'] == '1'
    for key in ('host_crc_errors', 'host_framing_errors', 'board_framing_errors', 'board_seq_gaps',
                'watchdog_trips', 'reconnects', 'rejected_commands', 'host_watchdog_trips',
                'laser_resends', 'laser_mismatch_faults', 'bad_telemetry', 'laser_wanted'):
        assert key in values
    assert probe.diagnostics[-1].status[0].hardware_id == str(board.port)


def test_bad_commands_rejected_or_clamped_and_the_node_keeps_running(context, executor, board):
    probe = Probe(context, executor)
    driver = start_driver(context, executor, board.port)
    wait_linked(probe, driver)
    probe.spin_commanding(lambda: probe.joint_states and near(probe.joint_states[-1].position, [0.1, 0.1]),
                          5.0, [0.1, 0.1])
    for bad in ([math.nan, 0.0], [0.0, math.inf]):
        probe.command(bad)
    probe.command([0.0], names=['pan_joint'])                  # missing tilt_joint
    spin_until(executor, lambda: driver.board.counts['rejected_commands'] == 3, timeout=3.0)
    assert near(probe.joint_states[-1].position, [0.1, 0.1])   # nothing moved
    # Out of range: clamped to the limits (pan +90 deg, tilt -60 deg), not refused.
    probe.spin_commanding(
        lambda: near(probe.joint_states[-1].position, [math.pi / 2, -math.pi / 3]), 5.0, [9.0, -9.0])
    assert driver.board.counts['clamped_commands'] > 0
    assert driver.board.telemetry.rejected == 0                      # nothing bad reached the board


@pytest.fixture()
def watched_board():
    """The emulator, logging its laser output: the ground truth of what the beam did."""
    emu = BoardEmulator(watch_laser=True).start()
    yield emu
    emu.stop()


def light_up(probe, driver, board):
    probe.spin_commanding(lambda: board.laser and driver.board.telemetry is not None and driver.board.telemetry.laser,
                          5.0, [0.0, 0.0], laser=True)


def test_laser_goes_off_after_commands_stop_though_laser_true_goes_on(context, executor, watched_board):
    """Commands stop, /rlp/laser true goes on: the driver's watchdog or the board's switches
    the board's laser off, never before 200 ms (less the board's millisecond). (That it trips at 200 ms exactly is LaserGate's test on
    a virtual clock; bench/laser_off_latency.py measures the real delay. Here the upper
    bound is only a sanity deadline, so a loaded machine cannot fail the test.)"""
    probe = Probe(context, executor)
    driver = start_driver(context, executor, watched_board.port)
    wait_linked(probe, driver)
    light_up(probe, driver, watched_board)
    board_trips = driver.board.telemetry.watchdog_trips
    probe.command([0.0, 0.0])
    stopped = time.monotonic()
    # /rlp/laser true goes on at 20 Hz: it must not keep the beam on.
    probe.spin_commanding(lambda: not watched_board.laser, 2.0, None, laser=True)
    off_at = watched_board.laser_events[-1][0]
    # (The board counts whole milliseconds, as a board's millis() does: its 200 ms may be 199.x.)
    assert 0.199 <= off_at - stopped < 2.0, off_at - stopped
    # The board's watchdog trips; the driver's trips too unless the board's acted a poll before
    # it (the board's trip then drops the driver's request: board_link.py).
    probe.spin_commanding(lambda: driver.board.telemetry.watchdog_trips == board_trips + 1, 2.0, None,
                          laser=True)
    assert driver.board.gate.trips <= 1 and not driver.board.gate.wanted(time.monotonic())


def test_laser_topic_alone_or_with_nan_commands_never_lights_the_board(context, executor, watched_board):
    probe = Probe(context, executor)
    driver = start_driver(context, executor, watched_board.port)
    wait_linked(probe, driver)
    # /rlp/laser true at 20 Hz and no joint command: 20 requests reach the driver.
    requests = []
    probe.node.create_subscription(Bool, '/rlp/laser', requests.append, 50)
    probe.spin_commanding(lambda: len(requests) >= 20, 5.0, None, laser=True)
    # Then with NaN and inf joint commands, all rejected.
    probe.spin_commanding(lambda: driver.board.counts['rejected_commands'] >= 20, 5.0, [math.nan, 0.0], laser=True)
    probe.spin_commanding(lambda: driver.board.counts['rejected_commands'] >= 40, 5.0, [0.0, math.inf], laser=True)
    seen = len(probe.joint_states)
    spin_until(executor, lambda: len(probe.joint_states) > seen + 2)      # telemetry after all that
    assert watched_board.laser_events == [] and not driver.board.telemetry.laser
    assert driver.board.telemetry.rejected == 0             # nothing bad, no LASER on, reached the board

    def diagnostics_laser():
        values = {kv.key: kv.value for kv in probe.diagnostics[-1].status[0].values} if probe.diagnostics else {}
        return values.get('laser')
    probe.spin_commanding(lambda: diagnostics_laser() == 'off' and len(probe.diagnostics) >= 2,
                          5.0, [0.0, math.inf], laser=True)
    # Valid commands with the same requests light it: the test could have seen a beam.
    light_up(probe, driver, watched_board)


@pytest.mark.parametrize('positions, names', [([math.nan, 0.0], NAMES), ([0.0, 0.0], ['pan_joint', 'roll']),
                                              ([0.0], NAMES)], ids=['nan', 'unknown_joint', 'one_position'])
def test_a_bad_command_mid_episode_switches_the_board_laser_off_at_once(context, executor, watched_board,
                                                                        positions, names):
    probe = Probe(context, executor)
    driver = start_driver(context, executor, watched_board.port)
    wait_linked(probe, driver)
    light_up(probe, driver, watched_board)
    trips = driver.board.gate.trips
    # The first bad command: its callback has sent LASER off before it returns.
    probe.spin_commanding(lambda: driver.board.counts['rejected_commands'] >= 1, 5.0, positions, laser=True,
                          names=names)
    assert driver.board.gate.sent is False and not driver.board.gate.wanted(time.monotonic())
    probe.spin_commanding(lambda: not watched_board.laser, 5.0, positions, laser=True, names=names)
    assert driver.board.gate.trips == trips          # off because of the bad command, not a watchdog


def test_a_stale_command_switches_the_board_laser_off_and_a_fresh_one_lights_it(context, executor, watched_board):
    """A command stamped more than the watchdog period ago (a queue replayed after a stall) or
    ahead (another clock) is refused like a bad one; one stamped now is a command."""
    probe = Probe(context, executor)
    driver = start_driver(context, executor, watched_board.port)
    wait_linked(probe, driver)
    probe.stamp_offset_s = 0.0
    light_up(probe, driver, watched_board)
    for offset_s in (-1.0, +1.0):
        probe.stamp_offset_s = offset_s
        before, trips = driver.board.counts['stale_commands'], driver.board.gate.trips
        # The first stale command's callback has sent LASER off before it returns.
        probe.spin_commanding(lambda: driver.board.counts['stale_commands'] > before, 5.0, [0.0, 0.0], laser=True)
        assert driver.board.gate.sent is False and not driver.board.gate.wanted(time.monotonic())
        probe.spin_commanding(lambda: not watched_board.laser, 5.0, [0.0, 0.0], laser=True)
        assert driver.board.gate.trips == trips      # off because of the stamp, not a watchdog
        probe.stamp_offset_s = 0.0
        light_up(probe, driver, watched_board)


def test_nan_telemetry_is_dropped_and_counted(context, executor):
    """A board (a pty peer) that reports NaN joints: never republished on /joint_states."""
    board = ScriptedBoard(positions=[math.nan, 0.0])
    try:
        probe = Probe(context, executor)
        driver = start_driver(context, executor, board.port)
        spin_until(executor, lambda: driver.board.counts['bad_telemetry'] >= 5, timeout=10.0)
        board.positions = [0.1, 0.2]
        spin_until(executor, lambda: probe.joint_states, timeout=5.0)
        assert all(all(math.isfinite(v) for v in m.position) for m in probe.joint_states)
    finally:
        executor.remove_node(driver)
        driver.destroy_node()
        board.stop()


def test_unplug_and_replug_reconnects_with_the_laser_off(context, executor, board):
    probe = Probe(context, executor)
    driver = start_driver(context, executor, board.port)
    wait_linked(probe, driver)
    probe.spin_commanding(lambda: driver.board.telemetry is not None and driver.board.telemetry.laser, 5.0,
                          [0.2, 0.0], laser=True)
    board.kill()                                               # unplugged
    probe.spin_commanding(lambda: driver.board.state == DOWN, 3.0, [0.2, 0.0], laser=True)
    # It keeps running and retrying, and says so on /diagnostics.
    def reported_down():
        for array in probe.diagnostics:
            status = array.status[0]
            values = {kv.key: kv.value for kv in status.values}
            if values['link'] == 'down' and status.level == status.ERROR:
                return status
        return None
    spin_until(executor, reported_down, timeout=3.0)
    assert driver.board.state == DOWN and reported_down().message.startswith('link down: ')

    replugged = BoardEmulator(link=board.link).start()
    try:
        probe.spin_commanding(lambda: driver.board.state == UP and driver.board.telemetry is not None, 5.0, [0.2, 0.0])
        assert driver.board.counts['reconnects'] == 2
        # Joint commands alone keep the laser off after the reconnect...
        seen = []
        deadline = time.monotonic() + 0.5
        probe.spin_commanding(lambda: seen.append(driver.board.telemetry.laser) or time.monotonic() > deadline,
                              2.0, [0.2, 0.0])
        assert not any(seen)
        # ...until a fresh laser command arrives.
        probe.spin_commanding(lambda: driver.board.telemetry.laser, 3.0, [0.2, 0.0], laser=True)
        assert near(probe.joint_states[-1].position, [0.2, 0.0], tol=1e-2)
    finally:
        replugged.stop()


def test_faulty_line_keeps_commands_flowing_and_counters_rising(context, executor, board):
    with FaultyLine(board.pty, drop=0.01, flip=0.01, seed=3) as line:
        probe = Probe(context, executor)
        driver = start_driver(context, executor, line.port, handshake_timeout_s=0.6)
        wait_linked(probe, driver)
        probe.spin_commanding(
            lambda: (len(probe.joint_states) > 30 and driver.board.telemetry is not None and driver.board.telemetry.seq_gaps > 0
                     and driver.board.link.decoder.crc_errors + driver.board.link.decoder.framing_errors > 5
                     and probe.joint_states and near(probe.joint_states[-1].position, [-0.3, 0.2], tol=1e-2)),
            10.0, [-0.3, 0.2], laser=True)
        assert line.dropped and line.flipped
        t = driver.board.telemetry
        assert t.crc_errors + t.framing_errors > 0


def test_a_lost_laser_off_is_resent_until_the_board_agrees(context, executor, watched_board):
    """1 % drops and 1 % flips on the line, and each trial's LASER off frame lost for sure:
    the driver sees the board's laser bit still on in telemetry and resends, so the beam goes
    off while commands keep flowing (without the resend it stays on for good). The bound, a
    resend at the first telemetry showing the laser on 40 ms after a send, is LaserGate's
    test; bench/laser_off_latency.py measures it: p99 91 ms here."""
    with FaultyLine(watched_board.pty, drop=0.01, flip=0.01, seed=11) as line:
        probe = Probe(context, executor)
        driver = start_driver(context, executor, line.port, handshake_timeout_s=0.6)
        wait_linked(probe, driver)
        for _ in range(6):
            light_up(probe, driver, watched_board)
            line.drop_host_frames(1, lambda m: isinstance(m, P.Laser) and not m.on)
            probe.laser(False)
            probe.spin_commanding(lambda: not watched_board.laser, 10.0, [0.0, 0.0])
        assert line.frames_dropped == 6                  # every first LASER off was lost
        assert driver.board.gate.resends >= 6 and driver.board.gate.trips == 0   # resent, not timed out


def test_a_board_laser_stuck_on_is_an_error_and_joint_targets_are_withheld(context, executor):
    """A faulty board (a pty peer) that reports its laser on whatever it is told: past 500 ms
    of disagreement /diagnostics says ERROR and the driver stops sending joint targets, which
    a real board's watchdog answers by switching the laser off."""
    board = ScriptedBoard(positions=[0.0, 0.0], laser=True)
    try:
        probe = Probe(context, executor)
        driver = start_driver(context, executor, board.port)
        wait_linked(probe, driver)

        def error_reported():
            return any(a.status[0].level == a.status[0].ERROR and 'laser fault' in a.status[0].message
                       for a in probe.diagnostics)
        probe.spin_commanding(lambda: error_reported() and driver.board.counts['withheld_commands'] >= 3,
                              10.0, [0.1, 0.1], laser=False)
        assert driver.board.gate.holding and driver.board.gate.mismatch_faults == 1 and driver.board.gate.resends >= 5
        sent = len(board.received)
        probe.spin_commanding(lambda: driver.board.counts['withheld_commands'] >= 8, 5.0, [0.1, 0.1], laser=False)
        assert not any(isinstance(m, P.JointTargets) for m in board.received[sent:])
        board.laser = False                 # the board's watchdog acted: targets flow again
        probe.spin_commanding(lambda: not driver.board.gate.holding, 5.0, [0.1, 0.1], laser=False)
        sent = len(board.received)
        probe.spin_commanding(lambda: any(isinstance(m, P.JointTargets) for m in board.received[sent:]),
                              5.0, [0.1, 0.1], laser=False)
    finally:
        executor.remove_node(driver)
        driver.destroy_node()
        board.stop()


def test_a_driver_stopped_while_lit_sends_laser_off_last(context, executor):
    """destroy_node (what SIGINT and SIGTERM end in, node_main.run) switches the board's laser
    off itself, rather than leaving it to the board's watchdog."""
    board = ScriptedBoard(positions=[0.0, 0.0], laser=False)
    try:
        probe = Probe(context, executor)
        driver = start_driver(context, executor, board.port)
        wait_linked(probe, driver)
        probe.spin_commanding(lambda: P.Laser(True) in board.received, 5.0, [0.1, 0.1], laser=True)
        executor.remove_node(driver)
        driver.destroy_node()
        lasers = lambda: [m for m in board.received if isinstance(m, P.Laser)]  # noqa: E731
        spin_until(executor, lambda: lasers()[-1] == P.Laser(False), timeout=5.0)
        assert driver.board.state == DOWN and driver.board.status == 'closed'
    finally:
        board.stop()


def test_version_mismatch_is_a_clear_error(context, executor, capfd):
    board = ScriptedBoard(version=2)
    try:
        driver = start_driver(context, executor, board.port)
        spin_until(executor, lambda: driver.board.status == 'version mismatch', timeout=5.0)
        assert driver.board.state == DOWN and driver.board.hello is None
        err = capfd.readouterr().err
        assert 'protocol version mismatch: the board on' in err and 'speaks version 2' in err
    finally:
        executor.remove_node(driver)
        driver.destroy_node()
        board.stop()


def test_a_missing_port_is_retried_not_fatal(context, executor, tmp_path):
    driver = start_driver(context, executor, tmp_path / 'no_such_tty')
    spin_until(executor, lambda: driver.board.counts['open_failures'] >= 2, timeout=10.0)   # retried
    assert driver.board.state == DOWN and 'cannot open' in driver.board.status


def test_start_publishes_the_episode_number_and_stamp(context, executor, board):
    probe = Probe(context, executor)
    driver = start_driver(context, executor, board.port)
    episodes = []
    probe.node.create_subscription(Header, '/rlp/episode', episodes.append, EPISODE_QOS)
    client = probe.node.create_client(Trigger, '/rlp/start')
    spin_until(executor, client.service_is_ready)
    for number in (1, 2):
        before = driver.get_clock().now().nanoseconds
        future = client.call_async(Trigger.Request())
        spin_until(executor, lambda: future.done() and len(episodes) == number)
        assert future.result().success and f'episode {number} started' in future.result().message
        stamp = stamp_ns(episodes[-1].stamp)
        assert episodes[-1].frame_id == str(number) and stamp >= before


def node_command(executable):
    """`ros2 run rlp_driver_pkg EXE` when the workspace is sourced, else `python -m` on the source."""
    try:
        from ament_index_python.packages import get_package_prefix
        get_package_prefix('rlp_driver_pkg')
        return ['ros2', 'run', 'rlp_driver_pkg', executable], dict(os.environ)
    except Exception:   # PackageNotFoundError, or no AMENT_PREFIX_PATH at all
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO / 'rlp_driver_pkg'),
                                                            os.environ.get('PYTHONPATH', '')]))
        return [sys.executable, '-m', f'rlp_driver_pkg.{executable}'], env


def test_driver_node_as_a_process_with_ros_args(context, executor, board):
    cmd, env = node_command('driver_node')
    proc = subprocess.Popen(cmd + ['--ros-args', '-p', f'port:={board.port}'], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        probe = Probe(context, executor)
        probe.spin_commanding(lambda: probe.joint_states and near(probe.joint_states[-1].position, [0.25, 0.1]),
                              15.0, [0.25, 0.1])
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=10)
        assert proc.returncode == 0, out
        assert 'Traceback' not in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_bad_parameters_are_a_one_line_error():
    cmd, env = node_command('driver_node')
    proc = subprocess.run(cmd + ['--ros-args', '-p', 'joint_min:=[0.0]'], env=env,
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip() and not line.startswith('[ros2run]')]
    assert len(lines) == 1 and lines[0].startswith('driver_node: joint_min/joint_max need one value per joint')


@pytest.mark.parametrize('name, value, words', [
    ('poll_hz', 0.0, 'poll_hz must be in'), ('poll_hz', -1.0, 'poll_hz must be in'),
    ('watchdog_ms', -5, 'watchdog_ms must be in'), ('watchdog_ms', 0, 'watchdog_ms must be in'),
    ('watchdog_ms', 201, r'watchdog_ms must be in \(0, 200\], got 201')])
def test_bad_rates_and_periods_are_refused_at_start_up(context, name, value, words):
    with pytest.raises(ValueError, match=words):
        DriverNode(context=context, parameter_overrides=[Parameter(name, value=value)])
