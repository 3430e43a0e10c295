"""What `ros2` sets up before a verb runs, for itself and every process it starts.

- The venv as a ROS prefix: the Jazzy wheels install their share/ (message definitions, the
  ament index) under sys.prefix, which a sourced workspace does not put in AMENT_PREFIX_PATH.
- DDS on this machine only, as config/localhost_dds.sh does for a sourced workspace.
"""
import os
import pathlib
import sys

PROFILE = pathlib.Path(__file__).resolve().parent / 'fastdds_localhost.xml'


def add_venv_prefix(environ):
    if not os.path.isdir(os.path.join(sys.prefix, 'share', 'ament_index')):
        return
    paths = [p for p in environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in paths:
        environ['AMENT_PREFIX_PATH'] = os.pathsep.join([*paths, sys.prefix])


def localhost_dds(environ, profile=PROFILE):
    """Our Fast DDS profile unless the user has one or chose a discovery range of their own.

    LOCALHOST becomes SYSTEM_DEFAULT: under LOCALHOST rmw_fastrtps_cpp replaces the profile's
    transports with its own, which bind UDP sockets to 0.0.0.0 and every interface.
    """
    if environ.get('FASTRTPS_DEFAULT_PROFILES_FILE'):
        return
    if environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST') != 'LOCALHOST':
        return
    environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile)
    environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'


def prepare(environ=os.environ):
    add_venv_prefix(environ)
    localhost_dds(environ)
