"""The robot's URDF, shipped as package data (the same robot as kinematics.py)."""
import importlib.resources


def urdf_path():
    """Filesystem path of the shipped URDF (works from a source tree, pip or colcon install)."""
    return str(importlib.resources.files('rlp_description') / 'data' / 'rlp.urdf')
