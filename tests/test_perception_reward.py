"""SPR reward (eqs 17-22), SDC factor (eqs 23-24) and episode bookkeeping, by hand."""
import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_perception_pkg'))

from rlp_perception_pkg import synthetic  # noqa: E402
from rlp_perception_pkg.prr import PRR  # noqa: E402
from rlp_perception_pkg.reward import REWARD_TERMS, SPRReward, reward_params, spr_terms  # noqa: E402

EPS = 1e-6


def one(step):
    """The RewardStep of a single env as plain numbers."""
    return {k: (v[0].item() if isinstance(v, np.ndarray) else v) for k, v in vars(step).items()}


def test_terms_from_masks_by_hand():
    # A 4-pixel laser over a pattern it half covers.
    laser = np.zeros((5, 5), bool)
    laser[1:3, 1:3] = True
    pattern = np.zeros((5, 5), bool)
    pattern[1:3, 2] = True
    pattern[4, 4] = True
    laser_px, overlap_px = laser.sum(), (laser & pattern).sum()
    assert (laser_px, overlap_px) == (4, 2)
    e, r_p, r_c, r_m = spr_terms(laser_px, overlap_px, combo=3, miss=2)
    assert e == pytest.approx((4 - 2 + EPS) / (4 + EPS), rel=1e-15)
    assert r_p == pytest.approx(math.exp(-3 * (4 - 2 + EPS) / (4 + EPS)), rel=1e-15)
    assert r_c == pytest.approx(math.exp(-5 / (3 + EPS)), rel=1e-15)
    assert r_m == pytest.approx(math.exp(-10), rel=1e-15)


def test_an_episode_step_by_step():
    reward = SPRReward()
    reward.reset()

    # Step 1 reduces: counts before it are combo 0, miss 0.
    s = one(reward.step([12], [10]))
    e = (12 - 10 + EPS) / (12 + EPS)
    assert s['e'] == pytest.approx(e, rel=1e-15)
    assert s['r_p'] == pytest.approx(math.exp(-3 * e), rel=1e-15)
    assert s['r_c'] == 0.0                                   # exp(-5 / 1e-6)
    assert s['r_m'] == 1.0
    assert s['reward'] == pytest.approx(0.7 * math.exp(-3 * e) + 0.15, rel=1e-15)
    assert (s['reduced'], s['combo'], s['miss']) == (True, 1, 0)
    assert not s['terminated'] and not s['truncated'] and s['penalty'] == 0

    # Step 2 reduces again: combo 1 enters the reward.
    s = one(reward.step([9], [9]))
    assert s['e'] == pytest.approx(EPS / (9 + EPS), rel=1e-12)
    assert s['reward'] == pytest.approx(
        0.7 * math.exp(-3 * EPS / (9 + EPS)) + 0.15 * math.exp(-5 / (1 + EPS)) + 0.15, rel=1e-15)
    assert (s['combo'], s['miss']) == (2, 0)

    # Step 3 misses (the laser is on the board, off the pattern): e = 1.
    s = one(reward.step([10], [0]))
    assert s['e'] == 1.0
    assert s['reward'] == pytest.approx(
        0.7 * math.exp(-3) + 0.15 * math.exp(-5 / (2 + EPS)) + 0.15, rel=1e-15)
    assert (s['reduced'], s['combo'], s['miss']) == (False, 0, 1)

    # Step 4: no laser on the plane: r^- = -1 and the episode is terminated.
    s = one(reward.step([0], [0]))
    assert s['r_m'] == pytest.approx(math.exp(-5), rel=1e-15)
    assert s['penalty'] == -1.0
    assert s['reward'] == pytest.approx(0.7 * math.exp(-3) + 0.15 * math.exp(-5) - 1, rel=1e-15)
    assert s['terminated'] and not s['truncated']
    assert (s['combo'], s['miss']) == (0, 2)


def test_sdc_scales_r_p_only():
    reward = SPRReward()
    reward.reset(tau=0.1)
    s = one(reward.step([12], [10]))
    e = (12 - 10 + EPS) / (12 + EPS)
    r_p = math.exp(-3 * e) * (1 - math.exp(-20 * 0.1))
    assert s['r_p'] == pytest.approx(r_p, rel=1e-15)
    assert s['reward'] == pytest.approx(0.7 * r_p + 0.15, rel=1e-15)
    reward.reset(tau=0.0)
    assert one(reward.step([12], [10]))['r_p'] == 0.0
    reward.reset()
    assert one(reward.step([12], [10]))['r_p'] == pytest.approx(math.exp(-3 * e), rel=1e-15)


@pytest.mark.parametrize('terms', ['pr_cb_ms', 'pr_cb', 'pr'])
def test_the_reward_ablation_keeps_only_its_terms(terms):
    """Fig. 16: PR is r_p alone, PR+CB adds the combo reward, PR+CB+MS is eq. 22; the best
    step is worth 1 in each, the off-plane penalty is the same."""
    w_p, w_c, w_m = REWARD_TERMS[terms]
    assert w_p + w_c + w_m == pytest.approx(1.0)
    reward = SPRReward(params=reward_params(terms))
    reward.reset()
    steps = [one(reward.step([10], [10])), one(reward.step([10], [10])),  # combo 0, then 1
             one(reward.step([10], [0])), one(reward.step([10], [0]))]    # miss 0, then 1
    for s in steps:
        expected = w_p * s['r_p'] + w_c * s['r_c'] + w_m * s['r_m']
        assert s['reward'] == pytest.approx(expected, rel=1e-12)
    assert steps[1]['reward'] - steps[0]['reward'] == pytest.approx(w_c * math.exp(-5 / (1 + EPS)), rel=1e-9)
    assert steps[2]['reward'] - steps[3]['reward'] == pytest.approx(w_m * (1 - math.exp(-5)) + w_c * math.exp(-5 / (2 + EPS)), rel=1e-9)
    off = one(reward.step([0], [0]))
    assert off['reward'] == pytest.approx(w_p * off['r_p'] + w_c * off['r_c'] + w_m * off['r_m'] - 1.0)
    assert reward_params(terms).w_p == w_p


def test_an_unknown_reward_is_refused():
    with pytest.raises(ValueError, match='reward must be one of'):
        reward_params('pr_ms')


def test_more_than_40_misses_terminate():
    reward = SPRReward()
    reward.reset()
    for k in range(1, 41):
        s = one(reward.step([10], [0]))
        assert s['miss'] == k and not s['terminated']
    s = one(reward.step([10], [0]))
    assert s['miss'] == 41 and s['terminated'] and not s['truncated']


def test_256_steps_truncate_and_are_kept_apart_from_termination():
    reward = SPRReward()
    reward.reset()
    for k in range(1, 256):
        s = one(reward.step([10], [1]))
        assert not s['truncated'] and not s['terminated'], k
    s = one(reward.step([10], [1]))
    assert s['truncated'] and not s['terminated']
    assert s['combo'] == 256
    assert s['r_c'] == pytest.approx(math.exp(-5 / (255 + EPS)), rel=1e-15)


def test_each_end_says_what_ended_it():
    reward = SPRReward(3, reward_params(max_steps=41))
    reward.reset()
    # env 0 reduces throughout, 1 reduces and then leaves the plane, 2 never reduces
    for _ in range(40):
        step = reward.step([10, 10, 10], [1, 1, 0])
        assert list(step.ended_by()) == ['', '', '']
    step = reward.step([10, 0, 10], [1, 0, 0])
    # the 41st step reaches the frame cap for all three; a termination is named before it
    assert step.truncated.all() and list(step.terminated) == [False, True, True]
    assert list(step.ended_by()) == ['cap', 'off_plane', 'miss_limit']


def test_batched_envs_keep_their_own_counts():
    batch = SPRReward(3)
    batch.reset(tau=np.array([0.5, 1.0, 0.2]))
    singles = [SPRReward() for _ in range(3)]
    for s, tau in zip(singles, (0.5, 1.0, 0.2)):
        s.reset(tau=tau)
    rng = np.random.default_rng(0)
    for t in range(60):
        laser = rng.integers(0, 12, 3)
        overlap = np.minimum(laser, rng.integers(0, 3, 3))
        if t == 30:
            batch.reset([1], tau=0.7)
            singles[1].reset(tau=0.7)
        b = batch.step(laser, overlap)
        for i, single in enumerate(singles):
            s = single.step(laser[i:i + 1], overlap[i:i + 1])
            for name, value in vars(b).items():
                assert value[i] == getattr(s, name)[0], (t, i, name)


def test_prr_counts_drive_the_reward():
    scene = synthetic.random_scene(5, tau=1.0)
    prr, reward = PRR(), SPRReward()
    prr.reset(scene.render(dot_uv=(-0.15, 0.15)))
    reward.reset()
    on = prr.step(scene.render(dot_uv=(0.12, 0.0)))
    s = one(reward.step([on.laser_px], [on.overlap_px]))
    assert s['reduced'] and s['r_p'] > math.exp(-3 * 0.5)
    off = prr.step(scene.render(dot_xy=(92.0, 4.0)))
    s = one(reward.step([off.laser_px], [off.overlap_px]))
    assert s['terminated'] and s['penalty'] == -1.0
