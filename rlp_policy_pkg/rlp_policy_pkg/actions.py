"""What an action does (docs/design.md section 6), shared by the env and policy_node.

    a = (dx, dy, dz, tau): raw policy output
    x^d_0 = the point 0.8 m along the initial beam (rlp_base)
    x^d_t = x^d_{t-1} + ETA * clip(a[:3], -4, 4)
    joint targets = kinematics.aim(x^d_t): IK, clamped into the limits (paper eqs 1-3, 16)
"""
import numpy as np

from rlp_description import kinematics as K

ETA = 2.5e-3            # m of x^d per unit of action
ACTION_CLIP = 4.0       # |dx|, |dy|, |dz| <= 4: at most 1 cm per axis per frame
START_DISTANCE = 0.8    # m along the initial beam: x^d_0


def initial_target(joints):
    """x^d_0 (..., 3) for joint angles (..., 2): on the beam, START_DISTANCE out."""
    joints = np.asarray(joints, np.float64)
    return K.forward(joints[..., 0], joints[..., 1],
                     np.full(joints.shape[:-1], START_DISTANCE))


def integrate(xd, action):
    """x^d after the position part of `action` (..., 4 or 3); NaN counts as 0."""
    delta = np.nan_to_num(np.asarray(action, np.float64)[..., :3], nan=0.0)
    return xd + ETA * np.clip(delta, -ACTION_CLIP, ACTION_CLIP)
