"""Rotations, rigid transforms and the ray-plane test, vectorized over leading axes.

Angles in radians, right-handed, REP 103 frames. Every function accepts arrays with any
leading batch shape and returns float64 arrays.
"""
import numpy as np


def rot_x(a):
    """Rotation matrices about x, shape (..., 3, 3)."""
    return _rot(np.asarray(a, dtype=float), 1, 2)


def rot_y(a):
    """Rotation matrices about y, shape (..., 3, 3)."""
    return _rot(np.asarray(a, dtype=float), 2, 0)


def rot_z(a):
    """Rotation matrices about z, shape (..., 3, 3)."""
    return _rot(np.asarray(a, dtype=float), 0, 1)


def _rot(a, i, j):
    c, s = np.cos(a), np.sin(a)
    r = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    r[..., k, k] = 1.0
    r[..., i, i] = c
    r[..., j, j] = c
    r[..., i, j] = -s
    r[..., j, i] = s
    return r


def rpy_matrix(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF/REP 103 convention."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def matrix_to_quaternion(r):
    """Rotation matrix (3, 3) -> quaternion (x, y, z, w), pybullet's order."""
    r = np.asarray(r, dtype=float)
    w = np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    x = np.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0
    y = np.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0
    z = np.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0
    x = np.copysign(x, r[2, 1] - r[1, 2])
    y = np.copysign(y, r[0, 2] - r[2, 0])
    z = np.copysign(z, r[1, 0] - r[0, 1])
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def quaternion_to_matrix(q):
    """Quaternion (x, y, z, w) -> rotation matrix (3, 3)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def ray_plane(origin, direction, plane_point, plane_normal):
    """Distance t >= 0 along each ray to its plane, and the hit point.

    t is NaN where the ray is parallel to the plane or the plane lies behind it.
    """
    origin, direction = np.asarray(origin, float), np.asarray(direction, float)
    plane_point, plane_normal = np.asarray(plane_point, float), np.asarray(plane_normal, float)
    denom = np.sum(direction * plane_normal, axis=-1)
    with np.errstate(divide='ignore', invalid='ignore'):
        t = np.sum((plane_point - origin) * plane_normal, axis=-1) / denom
    t = np.where((np.abs(denom) > 1e-12) & (t >= 0.0), t, np.nan)
    return t, origin + t[..., None] * direction


def base_to_world(points, base_position, base_yaw):
    """Points (..., 3) in rlp_base -> world, for a base at `base_position` turned by yaw."""
    r = rot_z(base_yaw)
    return np.einsum('...ij,...j->...i', r, np.asarray(points, float)) + base_position


def world_to_base(points, base_position, base_yaw):
    """Points (..., 3) in the world -> rlp_base."""
    r = rot_z(base_yaw)
    return np.einsum('...ji,...j->...i', r, np.asarray(points, float) - base_position)
