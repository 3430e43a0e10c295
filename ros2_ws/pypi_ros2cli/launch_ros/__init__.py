"""ROS-specific launch actions and substitutions: Node, PushRosNamespace, FindPackageShare."""
from . import actions, parameter_descriptions, substitutions

__all__ = ['actions', 'parameter_descriptions', 'substitutions']
