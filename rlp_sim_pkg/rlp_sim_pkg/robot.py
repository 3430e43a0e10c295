"""The RLP in pybullet: load the URDF (package data), drive the joints, read the beam.

Joint control is pybullet's position motor (POSITION_CONTROL). Bullet solves that motor as a
velocity constraint, v' = clip(kp (q* - q) / dt, +-v_max) when the effort limit is not hit,
which is exactly the first-order law `motion.py` integrates in numpy for the fast path.
"""
import numpy as np
import pybullet as p

from rlp_description import kinematics
from rlp_description.urdf import urdf_path

from .geometry import matrix_to_quaternion, quaternion_to_matrix, rot_z

POSITION_GAIN = 0.25      # kp of the position motor: 25 % of the error closed per 240 Hz step
EFFORT_LIMIT = 1.5        # N m, as the URDF
PAN, TILT, LASER = 0, 1, 2   # joint / link indices in the URDF


class Robot:
    """One RLP body in a pybullet client, base fixed at (position, yaw)."""

    def __init__(self, client, position=(0.0, 0.0, 0.0), yaw=0.0):
        self.client = client
        self.body = p.loadURDF(urdf_path(), useFixedBase=True,
                               flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        self.set_base(position, yaw)

    def set_base(self, position, yaw):
        self.position = np.asarray(position, float)
        self.yaw = float(yaw)
        p.resetBasePositionAndOrientation(
            self.body, self.position.tolist(), matrix_to_quaternion(rot_z(self.yaw)).tolist(),
            physicsClientId=self.client)

    def reset_joints(self, pan, tilt):
        """Teleport the joints (zero velocity) and hold them there."""
        for j, q in ((PAN, pan), (TILT, tilt)):
            p.resetJointState(self.body, j, float(q), 0.0, physicsClientId=self.client)
        self.command(pan, tilt)

    def command(self, pan, tilt):
        """Position targets for the motors, clamped into the joint limits."""
        pan, tilt = kinematics.clip_to_limits(pan, tilt)
        for j, q in ((PAN, pan), (TILT, tilt)):
            p.setJointMotorControl2(
                self.body, j, p.POSITION_CONTROL, targetPosition=float(q),
                positionGain=POSITION_GAIN, velocityGain=1.0, force=EFFORT_LIMIT,
                maxVelocity=kinematics.VELOCITY_LIMIT, physicsClientId=self.client)

    def joints(self):
        """(positions (2,), velocities (2,)) of pan and tilt."""
        s = p.getJointStates(self.body, [PAN, TILT], physicsClientId=self.client)
        return np.array([s[0][0], s[1][0]]), np.array([s[0][1], s[1][1]])

    def beam(self):
        """Beam origin and unit direction in the world, from pybullet's laser_link frame."""
        ls = p.getLinkState(self.body, LASER, computeForwardKinematics=True,
                            physicsClientId=self.client)
        origin, quat = np.array(ls[4]), ls[5]
        return origin, quaternion_to_matrix(quat)[:, 0]
