"""The RLP graph's contract, imported by every node, the launch files and the trainer.

    kinematics   the robot: joint names and limits, forward kinematics and IK (paper eqs 1-3)
    urdf         the URDF that describes the same robot (package data)
    topics       the graph's topic and service names (docs/design.md section 2)
    qos          the QoS profiles the graph agrees on
    stamps       builtin_interfaces/Time <-> nanoseconds
    episodes     following /rlp/episode: the current episode, stale frames
    image_msgs   sensor_msgs/Image <-> numpy RGB, with input checks
    commands     checking a JointState-style joint command (names, NaN, limits)
    launch_common  what the launch files share: the loopback-only DDS default, policy_node

It depends on no other rlp package, so the driver and policy nodes run on a robot without
the simulator installed.
"""
