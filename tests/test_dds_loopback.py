"""DDS stays on this machine: the project's Fast DDS profile binds loopback addresses only.

ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST alone is not enough with rmw_fastrtps_cpp (it binds
0.0.0.0 and the machine's other addresses), so config/localhost_dds.sh, sourced with the
workspace, names config/fastdds_localhost.xml unless the user chose otherwise.
"""
import ipaddress
import os
import pathlib
import subprocess

import psutil
import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
PROFILE = REPO / 'config' / 'fastdds_localhost.xml'


def bound_addresses(process):
    return [(c.type.name, c.laddr.ip) for kind in ('udp', 'tcp')
            for c in process.net_connections(kind=kind) if c.laddr]


def test_a_running_node_binds_loopback_addresses_only(ros2_process, chatter_env):
    talker = ros2_process('run', 'chatter', 'talker', env=chatter_env)
    talker.wait_for_line('Publishing')
    (node,) = talker.descendants()
    addresses = bound_addresses(node)
    assert any(kind == 'SOCK_DGRAM' for kind, _ in addresses), addresses  # DDS is up
    assert all(ipaddress.ip_address(ip).is_loopback for _, ip in addresses), addresses


def hook_environment(**env):
    """The DDS variables after sourcing config/localhost_dds.sh as setup.bash does."""
    env = {k: v for k, v in env.items() if v is not None}
    script = (f"RLP_DDS_PROFILE='{PROFILE}'; . '{REPO / 'config' / 'localhost_dds.sh'}'; "
              'echo "$FASTRTPS_DEFAULT_PROFILES_FILE|$ROS_AUTOMATIC_DISCOVERY_RANGE"')
    out = subprocess.run(['sh', '-c', script], env={'PATH': os.environ['PATH'], **env},
                         capture_output=True, text=True, check=True).stdout.strip()
    return tuple(out.split('|'))


@pytest.mark.parametrize('given,expected', [
    ({}, (str(PROFILE), 'SYSTEM_DEFAULT')),
    # under LOCALHOST rmw_fastrtps_cpp would replace the profile's transports
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}, (str(PROFILE), 'SYSTEM_DEFAULT')),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}, ('', 'SUBNET')),         # the user's network
    ({'FASTRTPS_DEFAULT_PROFILES_FILE': '/mine.xml'}, ('/mine.xml', '')),  # the user's profile
])
def test_the_workspace_hook_keeps_what_the_user_chose(given, expected):
    assert hook_environment(**given) == expected


@pytest.mark.parametrize('shell, setup', [('bash', 'setup.bash'), ('sh', 'setup.sh')])
def test_sourcing_the_workspace_applies_the_hook(shell, setup):
    """colcon runs the hook (rlp_description/colcon.pkg): it names the profile rlp_description
    installed, which is config/fastdds_localhost.xml under --symlink-install."""
    env = {'PATH': os.environ['PATH'], 'HOME': os.environ.get('HOME', '/tmp')}
    script = (f". '{REPO / 'ros2_ws' / 'install' / setup}'; "
              'echo "$FASTRTPS_DEFAULT_PROFILES_FILE"')
    out = subprocess.run([shell, '-c', script], env=env, capture_output=True, text=True,
                         check=True).stdout.strip()
    installed = REPO / 'ros2_ws' / 'install' / 'rlp_description' / 'share' / 'rlp_description'
    assert pathlib.Path(out) == installed / 'config' / 'fastdds_localhost.xml'
    assert pathlib.Path(out).resolve() == PROFILE.resolve()
