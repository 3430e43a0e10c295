"""The joint-command check that sim_node and driver_node share, without ROS traffic."""
import math

import pytest

from rlp_description import kinematics as K
from rlp_description.commands import BadCommand, joint_targets

NAMES = ['pan_joint', 'tilt_joint']
LIMITS = [(-math.pi / 2, math.pi / 2), (-math.pi / 3, math.pi / 4)]


def test_the_robots_joints_and_limits_are_these():
    assert list(K.JOINT_NAMES) == NAMES and [tuple(lim) for lim in K.JOINT_LIMITS] == LIMITS


def test_in_range_by_name_in_any_order():
    targets, clamped = joint_targets(['tilt_joint', 'pan_joint'], [0.1, -0.2], NAMES, LIMITS)
    assert targets == [-0.2, 0.1] and clamped == []


def test_unnamed_positions_follow_joint_names():
    assert joint_targets([], [0.3, 0.2], NAMES, LIMITS) == ([0.3, 0.2], [])


def test_out_of_range_clamped_with_reason():
    targets, clamped = joint_targets(NAMES, [3.0, -2.0], NAMES, LIMITS)
    assert targets == [math.pi / 2, -math.pi / 3]
    assert len(clamped) == 2 and clamped[0].startswith('pan_joint=3.000')


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_non_finite_rejected(bad):
    with pytest.raises(BadCommand, match='non-finite position tilt_joint'):
        joint_targets(NAMES, [0.0, bad], NAMES, LIMITS)


def test_malformed_rejected_with_reason():
    with pytest.raises(BadCommand, match='no position for tilt_joint'):
        joint_targets(['pan_joint'], [0.0], NAMES, LIMITS)
    with pytest.raises(BadCommand, match='2 names but 1 positions'):
        joint_targets(NAMES, [0.0], NAMES, LIMITS)
    with pytest.raises(BadCommand, match='3 positions without names'):
        joint_targets([], [0.0, 0.0, 0.0], NAMES, LIMITS)
    with pytest.raises(BadCommand, match='a joint named twice'):
        joint_targets(['pan_joint', 'tilt_joint', 'pan_joint'], [0.0, 0.1, 0.2], NAMES, LIMITS)

