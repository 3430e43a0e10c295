"""Tracer (tracer.py): one tracing episode without ROS, with a scripted policy."""
import numpy as np
import pytest

from rlp_description import kinematics as K
from rlp_policy_pkg.actions import ETA, initial_target
from rlp_policy_pkg.tracer import Tracer

OBS = np.zeros((1, 3, 96, 96), np.uint8)
JOINTS = np.array([0.2, -0.1])


class Scripted:
    """A policy that plays back `actions` and records what it was shown."""

    name, uses_tau_step = 'scripted', False

    def __init__(self, actions, uses_tau_step=False):
        self.actions, self.uses_tau_step, self.calls, self.resets = list(actions), uses_tau_step, [], 0

    def reset(self, n):
        self.resets += 1

    def act(self, obs, info):
        self.calls.append((obs.any(), bool(info['episode_start'][0]), bool(info['tau_step'][0])))
        return np.array([self.actions.pop(0)], np.float32)


def test_an_episode_starts_on_the_beam_and_moves_by_eta_per_unit():
    tracer = Tracer(Scripted([[0, 0, 0, 0], [1, 0, -2, 0]]), episode_frames=0)
    tracer.start()
    command, unsafe = tracer.step(OBS, JOINTS)
    assert unsafe is None and tracer.policy.resets == 1
    np.testing.assert_allclose(tracer.xd, initial_target(JOINTS))
    np.testing.assert_allclose(command, JOINTS, atol=1e-9)       # x^d_0 lies on the beam
    command, _ = tracer.step(OBS, None)                          # joints matter at the start only
    np.testing.assert_allclose(tracer.xd, initial_target(JOINTS) + ETA * np.array([1, 0, -2]))
    np.testing.assert_allclose(command, K.aim(tracer.xd))
    assert tracer.policy.calls == [(False, True, False), (False, False, False)]


def test_an_sdc_policy_first_sees_the_blank_tau_step():
    tracer = Tracer(Scripted([[0, 0, 0, 3], [0, 0, 0, 0]], uses_tau_step=True), episode_frames=0)
    tracer.start()
    tracer.step(OBS + 1, JOINTS)
    assert tracer.policy.calls == [(False, True, True), (True, False, False)]


def test_the_episode_ends_after_episode_frames():
    tracer = Tracer(Scripted([[0, 0, 0, 0]] * 3), episode_frames=3)
    tracer.start()
    for _ in range(3):
        assert tracer.active
        tracer.step(OBS, JOINTS)
    assert not tracer.active and tracer.frames == 3 and tracer.episodes == 1


@pytest.mark.parametrize('action', [[np.nan, 0, 0, 0], [0, np.inf, 0, 0]])
def test_a_non_finite_action_is_not_commanded_and_xd_stays(action):
    tracer = Tracer(Scripted([[0, 0, 0, 0], action]), episode_frames=0)
    tracer.start()
    tracer.step(OBS, JOINTS)
    before = tracer.xd.copy()
    command, (reason, detail) = tracer.step(OBS, None)
    assert command is None and reason == 'action' and 'non-finite action' in detail
    np.testing.assert_array_equal(tracer.xd, before)


def test_a_finite_action_whose_command_is_not_finite_is_not_commanded():
    """IK of an x^d gone non-finite (the action itself finite): no command, x^d stays."""
    tracer = Tracer(Scripted([[0, 0, 0, 0], [0.1, 0, 0, 0]]), episode_frames=0)
    tracer.start()
    tracer.step(OBS, JOINTS)
    tracer.xd = np.array([np.inf, 0.0, 0.0])
    command, (reason, detail) = tracer.step(OBS, None)
    assert command is None and reason == 'command' and 'non-finite command' in detail
    assert tracer.xd[0] == np.inf and tracer.frames == 2
