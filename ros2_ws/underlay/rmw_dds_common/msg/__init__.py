"""The rmw_dds_common messages, built from the .msg files beside this module."""
from rlp_underlay.interfaces import export

export(globals())
