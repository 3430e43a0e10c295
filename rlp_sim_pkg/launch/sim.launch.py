"""The simulated tracing graph: sim_node -> perception_node -> policy_node -> sim_node.

    ros2 launch rlp_sim_pkg sim.launch.py pattern:=lemniscate tau:=1.0 policy:=servo
    ros2 service call /rlp/start std_srvs/srv/Trigger     # start a tracing episode

policy:= and model:= left empty keep policy_node's defaults (the shipped model; policy:=servo
runs the training-free baseline). This file only names executables: rlp_sim_pkg gains no
dependency on the perception or policy packages (which depend on it).
"""
from launch import LaunchDescription
from launch.actions import OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from rlp_description.launch_common import argument, localhost_dds, tracing_nodes


def check_arguments(context):
    """Bad arguments end the launch with one line before any process starts."""
    from rlp_sim_pkg.node_params import check_parameter
    kinds = {'pattern': str, 'tau': float, 'seed': int, 'renderer': str, 'rate': float}
    for name, kind in kinds.items():
        text = LaunchConfiguration(name).perform(context)
        try:
            value = kind(text)
        except ValueError:
            raise RuntimeError(f'sim.launch.py: {name}:={text!r} is not a {kind.__name__}') from None
        reason = check_parameter(name, value)
        if reason:
            raise RuntimeError(f'sim.launch.py: {name}:={text}: {reason}')
    return []


def generate_launch_description():
    return LaunchDescription([
        *localhost_dds(),
        argument('pattern', 'circle', 'pattern name, superformula:m=..,n1=.. or a PNG path'),
        argument('tau', '0.0', 'randomization level in [0, 1]'),
        argument('seed', '0', 'seed of the first episode (then +1 per episode)'),
        argument('renderer', 'pybullet', 'pybullet | fast'),
        argument('rate', '20.0', 'camera frames per wall-clock second (20 = real time)'),
        OpaqueFunction(function=check_arguments),
        Node(package='rlp_sim_pkg', executable='sim_node', name='sim_node', output='screen',
             parameters=[{
                 'pattern': ParameterValue(LaunchConfiguration('pattern'), value_type=str),
                 'tau': ParameterValue(LaunchConfiguration('tau'), value_type=float),
                 'seed': ParameterValue(LaunchConfiguration('seed'), value_type=int),
                 'renderer': ParameterValue(LaunchConfiguration('renderer'), value_type=str),
                 'rate': ParameterValue(LaunchConfiguration('rate'), value_type=float),
             }]),
        *tracing_nodes(),
    ])
