"""Talker and listener (package `chatter`: test_cli_support.chatter_env), with a launch
argument for the talker's `rate` and a remapping of both."""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    rate = LaunchConfiguration('rate')
    topic = LaunchConfiguration('topic')
    return LaunchDescription([
        DeclareLaunchArgument('rate', default_value='5.0', description='Talker rate in Hz'),
        DeclareLaunchArgument('topic', default_value='/chatter_remapped',
                              description='Topic the two nodes talk on'),
        LogInfo(msg=['talker rate: ', rate, ' Hz on ', topic]),
        Node(package='chatter', executable='talker', name='talker',
             parameters=[{'rate': rate}], remappings=[('chatter', topic)], output='screen'),
        Node(package='chatter', executable='listener', name='listener',
             remappings=[('chatter', topic)], output='screen', emulate_tty=True),
    ])
