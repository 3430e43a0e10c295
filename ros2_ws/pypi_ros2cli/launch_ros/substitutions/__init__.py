"""ROS-specific substitutions."""
from launch.substitutions.find_package import FindPackagePrefix, FindPackageShare

from .executable_in_package import ExecutableInPackage

__all__ = ['ExecutableInPackage', 'FindPackagePrefix', 'FindPackageShare']
