# Sourced with the workspace (ros2_ws/install/setup.{sh,bash,zsh}): colcon runs it as
# rlp_description's environment hook (rlp_description/colcon.pkg), with COLCON_CURRENT_PREFIX
# at that package's install prefix, so a `colcon build` by hand keeps it too. RLP_DDS_PROFILE,
# if set, names the profile instead (the tests do).
#
# Keeps DDS on this machine unless the user chose otherwise: a Fast DDS profile of their own
# (FASTRTPS_DEFAULT_PROFILES_FILE), or a ROS_AUTOMATIC_DISCOVERY_RANGE other than LOCALHOST
# (SUBNET: the network). LOCALHOST itself becomes SYSTEM_DEFAULT ("use the middleware's
# configuration", i.e. the profile): under LOCALHOST rmw_fastrtps_cpp replaces the profile's
# transports with its own, which bind UDP sockets to 0.0.0.0 and to every interface.
if [ -z "${RLP_DDS_PROFILE:-}" ] && [ -n "${COLCON_CURRENT_PREFIX:-}" ]; then
  RLP_DDS_PROFILE="$COLCON_CURRENT_PREFIX/share/rlp_description/config/fastdds_localhost.xml"
fi
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ] && [ -n "${RLP_DDS_PROFILE:-}" ]; then
  case "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}" in
    LOCALHOST)
      export FASTRTPS_DEFAULT_PROFILES_FILE="$RLP_DDS_PROFILE"
      export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
      ;;
  esac
fi
unset RLP_DDS_PROFILE
