"""The tracing graph on the robot: camera_node + driver_node instead of sim_node.

    camera_node -> perception_node -> policy_node -> driver_node -> the board (serial)

    ros2 launch rlp_driver_pkg hardware.launch.py port:=/dev/ttyACM0 camera:=/dev/video0
    ros2 service call /rlp/start std_srvs/srv/Trigger     # start a tracing episode

Against the board emulator and a recorded video: `ros2 run rlp_driver_pkg rlp_board_emulator`
prints its pty; pass it as port:=, and the video as camera:= (loop:=true to replay it).
policy:= and model:= left empty keep policy_node's defaults. This file only names
executables: rlp_driver_pkg gains no dependency on the perception or policy packages.
"""
from launch import LaunchDescription
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from rlp_description.launch_common import argument, localhost_dds, tracing_nodes


def generate_launch_description():
    return LaunchDescription([
        *localhost_dds(),
        argument('port', '/dev/ttyUSB0', "the board's serial port (or the emulator's pty)"),
        argument('baud', '115200', 'serial baud rate'),
        argument('camera', '0', 'camera index, /dev/videoN, a video file or frames/%04d.png'),
        argument('rate', '20.0', 'camera frames per second'),
        argument('loop', 'false', 'replay a video file when it ends'),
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
        *tracing_nodes(),
    ])
