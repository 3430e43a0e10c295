"""rcl_interfaces: the parameter types rclpy nodes use (definitions as in ROS 2 Jazzy)."""
