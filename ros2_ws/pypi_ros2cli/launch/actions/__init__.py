"""Actions usable in launch files."""
from .declare_launch_argument import DeclareLaunchArgument
from .execute_process import ExecuteProcess
from .group_action import GroupAction
from .include_launch_description import IncludeLaunchDescription
from .log_info import LogInfo
from .opaque_function import OpaqueFunction
from .set_environment_variable import SetEnvironmentVariable, UnsetEnvironmentVariable
from .set_launch_configuration import (
    PopLaunchConfigurations, PushLaunchConfigurations, SetLaunchConfiguration)
from .shutdown_action import Shutdown
from .timer_action import TimerAction

__all__ = [
    'DeclareLaunchArgument',
    'ExecuteProcess',
    'GroupAction',
    'IncludeLaunchDescription',
    'LogInfo',
    'OpaqueFunction',
    'PopLaunchConfigurations',
    'PushLaunchConfigurations',
    'SetEnvironmentVariable',
    'SetLaunchConfiguration',
    'Shutdown',
    'TimerAction',
    'UnsetEnvironmentVariable',
]
