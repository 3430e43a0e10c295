"""Substitutions usable in launch files."""
from .environment_variable import EnvironmentVariable
from .find_package import FindPackagePrefix, FindPackageShare
from .launch_configuration import LaunchConfiguration
from .path_join_substitution import PathJoinSubstitution
from .python_expression import PythonExpression
from .text_substitution import TextSubstitution
from .this_launch_file import ThisLaunchFile, ThisLaunchFileDir
from ..substitution import SubstitutionFailure

__all__ = [
    'EnvironmentVariable',
    'FindPackagePrefix',
    'FindPackageShare',
    'LaunchConfiguration',
    'PathJoinSubstitution',
    'PythonExpression',
    'SubstitutionFailure',
    'TextSubstitution',
    'ThisLaunchFile',
    'ThisLaunchFileDir',
]
