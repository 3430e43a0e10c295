"""Analytic forward and inverse kinematics of the pan-tilt RLP (paper eqs 1-3, docs/design.md
section 4).

All in the robot frame `rlp_base` (REP 103: x forward, y left, z up). The pan joint turns
about z; the tilt axis is horizontal at height TILT_HEIGHT on the pan axis, positive tilt
raises the beam; the beam leaves the tilt origin and at zero angles points along +x.
The paper writes eqs 1-3 in DH frames; in REP 103 they reduce to the two atan2 below.
Vectorized: every function takes arrays of any (matching) leading shape.
"""
import numpy as np

TILT_HEIGHT = 0.119                      # m, the paper's d1
PAN_LIMITS = (-np.pi / 2, np.pi / 2)     # rad
TILT_LIMITS = (-np.pi / 3, np.pi / 4)    # rad
VELOCITY_LIMIT = 5.0                     # rad/s, both joints (URDF <limit velocity>)
JOINT_NAMES = ('pan_joint', 'tilt_joint')
JOINT_LIMITS = (PAN_LIMITS, TILT_LIMITS)   # (min, max) per joint, in JOINT_NAMES order

TILT_ORIGIN = np.array([0.0, 0.0, TILT_HEIGHT])


def beam_direction(pan, tilt):
    """Unit beam direction in rlp_base for joint angles (rad), shape (..., 3)."""
    pan, tilt = np.broadcast_arrays(np.asarray(pan, float), np.asarray(tilt, float))
    ct = np.cos(tilt)
    return np.stack([ct * np.cos(pan), ct * np.sin(pan), np.sin(tilt)], axis=-1)


def forward(pan, tilt, distance=1.0):
    """The point `distance` metres along the beam, in rlp_base, shape (..., 3)."""
    d = beam_direction(pan, tilt)
    return TILT_ORIGIN + np.asarray(distance, float)[..., None] * d


def inverse(target):
    """Joint angles (pan, tilt) whose beam passes through `target` (..., 3) in rlp_base.

    Eqs 1-3: with delta = target - tilt origin, pan = atan2(dy, dx),
    tilt = atan2(dz, sqrt(dx^2 + dy^2)). Not clipped; see clip_to_limits.
    """
    delta = np.asarray(target, float) - TILT_ORIGIN
    pan = np.arctan2(delta[..., 1], delta[..., 0])
    tilt = np.arctan2(delta[..., 2], np.hypot(delta[..., 0], delta[..., 1]))
    return pan, tilt


def within_limits(pan, tilt):
    """True where both angles lie within the joint limits."""
    pan, tilt = np.asarray(pan, float), np.asarray(tilt, float)
    return ((pan >= PAN_LIMITS[0]) & (pan <= PAN_LIMITS[1])
            & (tilt >= TILT_LIMITS[0]) & (tilt <= TILT_LIMITS[1]))


def clip_to_limits(pan, tilt):
    """Angles clamped into the joint limits."""
    return (np.clip(pan, *PAN_LIMITS), np.clip(tilt, *TILT_LIMITS))


def aim(target):
    """Joint targets (..., 2) = (pan, tilt) that aim the beam at `target` (..., 3), clamped."""
    return np.stack(clip_to_limits(*inverse(target)), axis=-1)
