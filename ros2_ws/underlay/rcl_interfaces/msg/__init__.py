"""The rcl_interfaces messages, built from the .msg files beside this module."""
from rlp_underlay.interfaces import export

export(globals())
