"""Analytic FK/IK of the RLP (rlp_description) against itself and against pybullet's link frames."""
import pathlib
import sys

import numpy as np
import pybullet as p
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_sim_pkg'))

from rlp_description import kinematics as K  # noqa: E402
from rlp_sim_pkg.geometry import base_to_world, ray_plane, world_to_base  # noqa: E402
from rlp_sim_pkg.robot import Robot  # noqa: E402


@pytest.fixture()
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(c)


def random_joints(rng, n):
    return rng.uniform(*K.PAN_LIMITS, n), rng.uniform(*K.TILT_LIMITS, n)


def test_urdf_matches_design(client):
    robot = Robot(client)
    info = [p.getJointInfo(robot.body, j, physicsClientId=client) for j in (0, 1)]
    assert [i[1].decode() for i in info] == list(K.JOINT_NAMES)
    assert np.allclose([info[0][8], info[0][9]], K.PAN_LIMITS)
    assert np.allclose([info[1][8], info[1][9]], K.TILT_LIMITS)
    assert all(i[11] == K.VELOCITY_LIMIT for i in info)
    origin, _ = robot.beam()
    assert np.allclose(origin, K.TILT_ORIGIN, atol=1e-9)


def test_pybullet_beam_equals_analytic_fk(client):
    rng = np.random.default_rng(1)
    robot = Robot(client, position=(0.03, -0.02, 0.01), yaw=0.1)
    pans, tilts = random_joints(rng, 200)
    for pan, tilt in zip(pans, tilts):
        robot.reset_joints(pan, tilt)
        origin, direction = robot.beam()
        expect = base_to_world(K.beam_direction(pan, tilt), np.zeros(3), robot.yaw)
        angle = np.arccos(np.clip(direction @ expect, -1, 1))
        assert angle < 1e-6
        assert np.allclose(origin, base_to_world(K.TILT_ORIGIN, robot.position, robot.yaw),
                           atol=1e-9)


def test_ik_of_fk_is_identity_over_the_range():
    rng = np.random.default_rng(2)
    pan, tilt = random_joints(rng, 10000)
    dist = rng.uniform(0.2, 3.0, pan.shape)
    pan2, tilt2 = K.inverse(K.forward(pan, tilt, dist))
    assert np.max(np.abs(pan2 - pan)) < 1e-12
    assert np.max(np.abs(tilt2 - tilt)) < 1e-12
    # FK of IK too, as a direction: the beam passes through the target.
    target = rng.uniform([0.3, -0.5, -0.3], [1.2, 0.5, 0.6], (1000, 3))
    d = K.beam_direction(*K.inverse(target))
    to_target = target - K.TILT_ORIGIN
    assert np.allclose(np.cross(d, to_target), 0, atol=1e-12)
    assert np.all(np.sum(d * to_target, axis=-1) > 0)


def test_pybullet_beam_from_ik_hits_reachable_targets(client):
    rng = np.random.default_rng(3)
    robot = Robot(client, position=(-0.02, 0.04, 0.0), yaw=-0.15)
    hits = 0
    while hits < 200:
        # targets on a board-like plane in front of the robot, in the world
        target = np.array([rng.uniform(0.6, 1.0), rng.uniform(-0.4, 0.4), rng.uniform(-0.2, 0.5)])
        pan, tilt = K.inverse(world_to_base(target, robot.position, robot.yaw))
        if not K.within_limits(pan, tilt):
            continue
        robot.reset_joints(pan, tilt)
        origin, direction = robot.beam()
        miss = np.linalg.norm(np.cross(direction, target - origin))   # distance ray-point
        assert miss < 1e-3
        hits += 1


def test_vectorized_shapes_and_limits():
    pan, tilt = K.inverse(np.zeros((4, 5, 3)) + [1.0, 0.0, K.TILT_HEIGHT])
    assert pan.shape == (4, 5) and np.allclose(pan, 0) and np.allclose(tilt, 0)
    assert K.beam_direction(np.zeros(7), 0.0).shape == (7, 3)
    assert K.within_limits(0.0, 0.0) and not K.within_limits(0.0, 1.0)
    assert K.clip_to_limits(3.0, -3.0) == (K.PAN_LIMITS[1], K.TILT_LIMITS[0])


def test_aim_is_ik_clamped_into_the_limits():
    points = np.array([[0.8, 0.1, 0.2], [0.1, -5.0, -3.0]])
    pan, tilt = K.clip_to_limits(*K.inverse(points))
    np.testing.assert_array_equal(K.aim(points), np.stack([pan, tilt], axis=-1))
    assert K.within_limits(*K.aim(points).T).all()
    t, hit = ray_plane(np.zeros(3), np.array([1.0, 0, 0]), np.array([2.0, 0, 0]),
                       np.array([-1.0, 0, 0]))
    assert t == 2.0 and np.allclose(hit, [2, 0, 0])
