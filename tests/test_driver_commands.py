"""Joint command checks and the per-reason log throttle of driver_node, without ROS traffic."""
import math
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg'))

from rlp_driver_pkg.commands import BadCommand, joint_targets  # noqa: E402
from rlp_driver_pkg.driver_node import ThrottledLog  # noqa: E402

NAMES = ['pan_joint', 'tilt_joint']
LIMITS = [(-math.pi / 2, math.pi / 2), (-math.pi / 3, math.pi / 4)]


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


class FakeLogger:
    def __init__(self):
        self.lines = []

    def warning(self, message):
        self.lines.append(message)


def test_throttled_log_is_per_reason_and_counts_the_rest():
    logger = FakeLogger()
    log = ThrottledLog(logger, period=60.0)
    for _ in range(100):
        log.warning('nan', 'joint command rejected')
        log.warning('clamp', 'joint command clamped')
    assert logger.lines == ['joint command rejected', 'joint command clamped']
    log._last['nan'] = -math.inf                        # the period has passed
    log.warning('nan', 'joint command rejected')
    assert logger.lines[-1] == 'joint command rejected (99 more since the last report)'
