"""The joints' motion law in numpy: what pybullet's position motor does, without pybullet.

Bullet solves POSITION_CONTROL (velocityGain 1, effort not saturated) as the velocity
constraint v = clip(kp (q* - q) / dt, +-v_max) each 240 Hz step, so the fast path integrates
exactly that; tests/test_sim_world.py holds it to pybullet's joints.
"""
import numpy as np

from rlp_description import kinematics as K

from .robot import POSITION_GAIN

PHYSICS_HZ = 240
FRAME_HZ = 20
SUBSTEPS = PHYSICS_HZ // FRAME_HZ
DT = 1.0 / PHYSICS_HZ
_LO = np.array([K.PAN_LIMITS[0], K.TILT_LIMITS[0]])
_HI = np.array([K.PAN_LIMITS[1], K.TILT_LIMITS[1]])


def clip_targets(targets):
    """(..., 2) pan/tilt targets clamped into the joint limits."""
    return np.clip(targets, _LO, _HI)


def track(q, targets, substeps=SUBSTEPS):
    """Advance joint positions q (..., 2) toward clamped targets; returns (q, velocity)."""
    targets = clip_targets(targets)
    vmax = K.VELOCITY_LIMIT
    v = np.zeros_like(q)
    for _ in range(substeps):
        v = np.clip(POSITION_GAIN * (targets - q) / DT, -vmax, vmax)
        q = q + v * DT
    return q, v
