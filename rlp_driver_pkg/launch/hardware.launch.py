"""The tracing graph on the robot: camera_node + driver_node instead of sim_node.

    camera_node -> perception_node -> policy_node -> driver_node -> the board (serial)

    ros2 launch rlp_driver_pkg hardware.launch.py port:=/dev/ttyACM0 camera:=/dev/video0
    ros2 service call /rlp/start std_srvs/srv/Trigger     # start a tracing episode

Against the board emulator and a recorded video: `ros2 run rlp_driver_pkg rlp_board_emulator`
prints its pty; pass it as port:=, and the video as camera:= (loop:=true to replay it).
policy:= and model:= left empty keep policy_node's defaults. This file only names
executables: rlp_driver_pkg gains no dependency on the perception or policy packages.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def policy_node(context):
    # Only what the user gave: an empty argument means "the node's own default".
    params = {name: LaunchConfiguration(name).perform(context) for name in ('policy', 'model')}
    params = {name: value for name, value in params.items() if value}
    return [Node(package='rlp_policy_pkg', executable='policy_node', name='policy_node',
                 parameters=[params] if params else [], output='screen')]


def localhost_dds():
    """DDS on this machine only, unless the user has a Fast DDS profile of their own or chose a
    discovery range (SUBNET: the network). LOCALHOST becomes SYSTEM_DEFAULT, the profile's own:
    under LOCALHOST rmw_fastrtps_cpp binds sockets to every interface."""
    if os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') or \
            os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST') != 'LOCALHOST':
        return []
    profile = os.path.join(get_package_share_directory('rlp_driver_pkg'), 'config',
                           'fastdds_localhost.xml')
    return [SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', profile),
            SetEnvironmentVariable('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SYSTEM_DEFAULT')]


def generate_launch_description():
    def arg(name, default, description):
        return DeclareLaunchArgument(name, default_value=default, description=description)

    return LaunchDescription([
        *localhost_dds(),
        arg('port', '/dev/ttyUSB0', "the board's serial port (or the emulator's pty)"),
        arg('baud', '115200', 'serial baud rate'),
        arg('camera', '0', 'camera index, /dev/videoN, a video file or frames/%04d.png'),
        arg('rate', '20.0', 'camera frames per second'),
        arg('loop', 'false', 'replay a video file when it ends'),
        arg('policy', '', "rl | servo (empty: policy_node's default, rl)"),
        arg('model', '', 'checkpoint path for policy:=rl (empty: the shipped model)'),
        Node(package='rlp_driver_pkg', executable='driver_node', name='driver_node',
             output='screen', parameters=[{
                 'port': ParameterValue(LaunchConfiguration('port'), value_type=str),
                 'baud': ParameterValue(LaunchConfiguration('baud'), value_type=int),
             }]),
        Node(package='rlp_driver_pkg', executable='camera_node', name='camera_node',
             output='screen', parameters=[{
                 'device': ParameterValue(LaunchConfiguration('camera'), value_type=str),
                 'rate_hz': ParameterValue(LaunchConfiguration('rate'), value_type=float),
                 'loop': ParameterValue(LaunchConfiguration('loop'), value_type=bool),
             }]),
        Node(package='rlp_perception_pkg', executable='perception_node',
             name='perception_node', output='screen'),
        OpaqueFunction(function=policy_node),
    ])
