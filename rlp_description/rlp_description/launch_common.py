"""What the sim and hardware launch files share: the DDS default, and perception_node plus
policy_node, the half of the graph that is the same on both."""
import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def localhost_dds():
    """DDS on this machine only (docs/design.md section 3), unless the user has a Fast DDS
    profile of their own or chose a discovery range (SUBNET: the network). LOCALHOST becomes
    SYSTEM_DEFAULT, the profile's own: under LOCALHOST rmw_fastrtps_cpp binds sockets to every
    interface."""
    if os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') or \
            os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST') != 'LOCALHOST':
        return []
    profile = os.path.join(get_package_share_directory('rlp_description'), 'config',
                           'fastdds_localhost.xml')
    return [SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', profile),
            SetEnvironmentVariable('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SYSTEM_DEFAULT')]


def policy_node(context):
    """policy_node with the launch's policy:= and model:=, for an OpaqueFunction. Only what the
    user gave: an empty argument means "the node's own default"."""
    params = {name: LaunchConfiguration(name).perform(context) for name in ('policy', 'model')}
    params = {name: value for name, value in params.items() if value}
    return [Node(package='rlp_policy_pkg', executable='policy_node', name='policy_node',
                 parameters=[params] if params else [], output='screen')]


def argument(name, default, description):
    return DeclareLaunchArgument(name, default_value=default, description=description)


def tracing_nodes():
    """The policy:= and model:= arguments, perception_node and policy_node."""
    return [
        argument('policy', '', "rl | servo (empty: policy_node's default, rl)"),
        argument('model', '', 'checkpoint path for policy:=rl (empty: the shipped model)'),
        Node(package='rlp_perception_pkg', executable='perception_node',
             name='perception_node', output='screen'),
        OpaqueFunction(function=policy_node),
    ]
