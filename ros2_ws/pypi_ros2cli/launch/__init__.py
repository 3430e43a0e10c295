"""The ROS 2 `launch` API for Python launch files, run by LaunchService.

Each process runs in its own process group and dies with the launch; see child_process.py.
"""
from . import actions, conditions, events, launch_description_sources, logging, substitutions
from .action import Action
from .condition import Condition
from .launch_context import LaunchContext
from .launch_description import LaunchDescription
from .launch_description_entity import LaunchDescriptionEntity
from .launch_service import LaunchService
from .some_substitutions_type import SomeSubstitutionsType, SomeSubstitutionsType_types_tuple
from .substitution import Substitution

__all__ = [
    'Action',
    'Condition',
    'LaunchContext',
    'LaunchDescription',
    'LaunchDescriptionEntity',
    'LaunchService',
    'SomeSubstitutionsType',
    'SomeSubstitutionsType_types_tuple',
    'Substitution',
    'actions',
    'conditions',
    'events',
    'launch_description_sources',
    'logging',
    'substitutions',
]
