"""pybullet world of the robotic laser pointer: robot, board, patterns, camera; sim_node."""
