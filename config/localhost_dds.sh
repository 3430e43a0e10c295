# Sourced by ros2_ws/install/setup.{sh,bash,zsh} (the Makefile adds the line after each
# colcon build, with RLP_DDS_PROFILE set to config/fastdds_localhost.xml).
#
# Keeps DDS on this machine unless the user chose otherwise: a Fast DDS profile of their own
# (FASTRTPS_DEFAULT_PROFILES_FILE), or a ROS_AUTOMATIC_DISCOVERY_RANGE other than LOCALHOST
# (SUBNET: the network). LOCALHOST itself becomes SYSTEM_DEFAULT ("use the middleware's
# configuration", i.e. the profile): under LOCALHOST rmw_fastrtps_cpp replaces the profile's
# transports with its own, which bind UDP sockets to 0.0.0.0 and to every interface.
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ] && [ -n "${RLP_DDS_PROFILE:-}" ]; then
  case "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}" in
    LOCALHOST)
      export FASTRTPS_DEFAULT_PROFILES_FILE="$RLP_DDS_PROFILE"
      export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
      ;;
  esac
fi
unset RLP_DDS_PROFILE
