"""ROS-specific launch actions."""
from .node import Node
from .push_ros_namespace import PushRosNamespace

__all__ = ['Node', 'PushRosNamespace']
