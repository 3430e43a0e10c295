"""The 25-d privileged state of docs/design.md section 6 (the critic's extra input).

  0-3    pan, tilt (rad), pan and tilt velocity (rad/s)
  4-7    RLP base x, y, z (m, world), yaw (rad)
  8-13   camera x, y, z (m, world), roll, pitch, yaw offsets from the nominal look-at (rad)
  14-18  board centre x, y, z (m, world), rotation about world y and z (rad)
  19-21  pattern texture offset x_p, y_p (m, plane) and rotation z_p (rad)
  22-24  laser point: where the beam meets the board's plane (m, world); 1 m along the beam
         if it points away from the plane
"""
import numpy as np

from .geometry import ray_plane

STATE_DIM = 25


def scene_part(scene):
    """Entries 4-21, fixed for an episode."""
    return np.concatenate([scene.base_position, [scene.base_yaw], scene.camera_position,
                           scene.camera_rpy, scene.board_position, scene.board_angles,
                           scene.texture_offset, [scene.texture_rotation]])


def laser_point(origin, direction, board_position, board_normal):
    """Beam meets the board plane; 1 m along the beam where it does not."""
    t, hit = ray_plane(origin, direction, board_position, board_normal)
    return np.where(np.isfinite(t)[..., None], hit, origin + direction)
