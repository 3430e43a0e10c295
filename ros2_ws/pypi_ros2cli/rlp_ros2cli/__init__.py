"""The `ros2` command: the verbs of ROS 2's ros2cli with the same arguments and output."""
