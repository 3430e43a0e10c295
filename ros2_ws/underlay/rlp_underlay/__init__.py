"""Internals of the ROS 2 underlay: DDS configuration, interface generation, the node graph.

Nothing outside the underlay imports this package: node code uses rclpy and the message
packages, exactly as on a real ROS 2 Jazzy install.
"""
