"""The learner's guard: PPO must learn, within seconds, a task a broken update cannot.

On the toy env's fixed layout the goal lies 40 px right of the start, every episode; the
reward is exp(-distance / 10 px) a frame. A random policy (the untrained one) scores about 1
an episode of 32 frames; walking right scores far more. A sign error in the surrogate, a
wrong log-probability, advantages that do not reach the actor or an optimizer left out
keep the return where it started. Runs in about 15 s on one core.
"""
import numpy as np
import pytest
import torch

from rlp_policy_pkg.config import Config
from rlp_policy_pkg.toy_env import ToyVectorEnv
from rlp_policy_pkg.trainer import Trainer

pytestmark = pytest.mark.usefixtures('one_torch_thread')


def returns(precision, iterations=10):
    cfg = Config(hidden=32, rollout_frames=512, envs_per_worker=8, seq_len=16,
                 minibatch_frames=128, epochs=4, actor_lr=1e-3, curriculum='eie', max_steps=32,
                 seed=0, precision=precision)
    trainer = Trainer(cfg, env=ToyVectorEnv(8, max_steps=32, end_prob=0.0, seed=0, layout='fixed'))
    return [trainer.train_iteration()['episode_reward'] for _ in range(iterations)]


@pytest.mark.parametrize('precision', ['fp32', 'bf16'])
def test_ppo_beats_the_random_policy_by_a_wide_margin(precision):
    curve = returns(precision)
    random_policy = curve[0]                        # the first rollout: the untrained policy
    assert random_policy < 2.0
    assert np.mean(curve[-3:]) > 3 * random_policy, [round(r, 2) for r in curve]


def test_a_broken_update_fails_the_guard(monkeypatch):
    """The guard can fail: with the advantages' sign flipped, the return does not rise."""
    from rlp_policy_pkg import ppo
    real = ppo.clipped_surrogate
    monkeypatch.setattr(ppo, 'clipped_surrogate', lambda ratio, adv, eps: real(ratio, -adv, eps))
    curve = returns('fp32')
    assert np.mean(curve[-3:]) < 2 * curve[0], [round(r, 2) for r in curve]
