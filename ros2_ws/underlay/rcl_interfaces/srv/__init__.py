"""The rcl_interfaces services, built from the .srv files beside this module."""
from rlp_underlay.interfaces import export

export(globals())
