"""Shared test set-up: every test process stays on loopback, in a domain of its own.

Tests run the real node classes with rclpy; a fresh domain id per pytest run keeps
concurrent runs on the same machine from hearing each other.
"""
import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]

# The project's Fast DDS profile (the rule of config/localhost_dds.sh): loopback only.
if not os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') and \
        os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST') == 'LOCALHOST':
    os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(REPO / 'config' / 'fastdds_localhost.xml')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
# Fast DDS computes ports from the domain id (7400 + 250 * id + ...): ids above ~232 are
# invalid, and each participant on the host takes 2 more ports, so stay well below.
if 'ROS_DOMAIN_ID' not in os.environ:
    os.environ['ROS_DOMAIN_ID'] = str(1 + os.getpid() % 100)
# Jazzy's rclpy checks message field types only when asked: the tests ask.
os.environ.setdefault('ROS_PYTHON_CHECK_FIELDS', '1')

# Fixtures every test module may use: an isolated rclpy Context, a SingleThreadedExecutor on
# it, `ros2_process` (a `ros2 ...` subprocess that is always stopped afterwards) and
# `chatter_env` (an environment with a talker and a listener to run).
from rclpy_helpers import context, executor  # noqa: E402,F401
from test_cli_support import chatter_env, ros2_process  # noqa: E402,F401


@pytest.fixture
def one_torch_thread():
    """Tiny networks: a second OpenMP thread only adds waiting, badly so on a busy 2-core box.
    Policy test modules opt in with `pytestmark = pytest.mark.usefixtures('one_torch_thread')`."""
    import torch                   # here, so test modules without torch do not import it
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
