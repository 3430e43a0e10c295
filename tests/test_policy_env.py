"""The SPR environment: Gymnasium's checker, the SDC tau step, same-step autoreset,
terminated vs truncated, determinism, and actions moving the dot as IK says."""
import pathlib
import sys

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('rlp_sim_pkg', 'rlp_perception_pkg', 'rlp_policy_pkg'):
    sys.path.insert(0, str(ROOT / pkg))

from rlp_perception_pkg.reward import sdc_scale  # noqa: E402
from rlp_policy_pkg.actions import ETA, initial_target  # noqa: E402
from rlp_policy_pkg.env import SPREnv  # noqa: E402
from rlp_policy_pkg.vector_env import SPRVectorEnv, nearest_pixels, sigmoid  # noqa: E402
from rlp_description import kinematics as K  # noqa: E402
from rlp_sim_pkg.geometry import world_to_base  # noqa: E402


def red_pixels(obs):
    """Count of saturated red pixels (the laser dot) in (3, H, W) observations."""
    r, g, b = (obs[..., c, :, :].astype(int) for c in range(3))
    return np.sum((r > 200) & (g < 60) & (b < 60), axis=(-1, -2))


def zeros(n):
    return np.zeros((n, 4), np.float32)


@pytest.mark.filterwarnings('ignore:.*(Box action space|symmetric and normalized)')
@pytest.mark.parametrize('tau_mode', ['fixed', 'policy'])
def test_gymnasium_env_checker_passes(tau_mode):
    # the action space is unbounded on purpose: raw Gaussian outputs, clipped by the env
    env = SPREnv('circle', tau=1.0, tau_mode=tau_mode)
    check_env(env, skip_render_check=True)
    env.close()


def test_spaces_and_info_shapes():
    env = SPRVectorEnv(3, seed=0)
    assert env.single_observation_space.shape == (3, 96, 96)
    assert env.single_observation_space.dtype == np.uint8
    assert env.single_action_space.shape == (4,)
    obs, info = env.reset()
    assert obs.shape == (3, 3, 96, 96) and obs.dtype == np.uint8
    assert info['state'].shape == (3, 25) and info['state'].dtype == np.float32
    assert info['laser_pixel'].shape == (3, 2)
    assert info['episode_start'].all() and not info['tau_step'].any()
    obs, reward, terminated, truncated, info = env.step(zeros(3))
    assert reward.shape == (3,) and reward.dtype == np.float32
    assert terminated.dtype == bool and truncated.dtype == bool
    assert not info['episode_start'].any()
    assert np.isfinite(info['laser_pixel']).all()       # the laser is on during episodes


def test_single_env_options_choose_pattern_tau_and_scene():
    env = SPREnv()
    obs, info = env.reset(seed=3, options={'pattern': 'spark', 'tau': 0.4, 'seed': 11})
    assert info['pattern'] == 'spark'
    assert info['tau'] == pytest.approx(0.4)
    scene = env.vec.world.scenes[0]
    assert (scene.pattern, scene.seed, scene.tau) == ('spark', 11, pytest.approx(0.4))
    assert info['state'].shape == (25,)


def test_tau_step_blank_observation_ignores_position_and_sets_tau():
    env = SPRVectorEnv(3, patterns=['circle'], tau_mode='policy', seed=5)
    obs, info = env.reset(options={'seeds': [7, 7, 7]})
    assert info['tau_step'].all() and info['episode_start'].all()
    assert not obs.any()                                   # blank observation
    assert not info['state'].any()

    logits = np.array([-2.0, 0.7, 0.7])
    actions = np.zeros((3, 4), np.float32)
    actions[:, 3] = logits
    actions[1, :3] = (4, 4, 4)                             # position parts that must be ignored
    actions[2, :3] = (-4, 2, -4)
    obs, reward, terminated, truncated, info = env.step(actions)
    assert not reward.any()                                # the tau step earns nothing
    assert not terminated.any() and not truncated.any()
    assert not info['tau_step'].any()
    tau = sigmoid(logits)
    np.testing.assert_allclose(info['tau'], tau, rtol=1e-6)
    # tau sets the episode's scene randomization ...
    assert [s.tau for s in env.world.scenes] == pytest.approx(list(tau))
    # ... and the reward's SDC factor r_p * (1 - exp(-20 tau))
    np.testing.assert_allclose(env.reward_fn.rp_scale, sdc_scale(tau))
    # position ignored: same seed and tau give the same first frame and x^d_0 on the beam
    np.testing.assert_array_equal(obs[1], obs[2])
    joints = np.array([s.initial_joints() for s in env.world.scenes])
    np.testing.assert_allclose(env.xd, initial_target(joints), atol=1e-12)
    assert obs.any() and not red_pixels(obs).any()         # the first real frame, laser still off

    obs, reward, *_ , info = env.step(zeros(3))
    assert red_pixels(obs).all() and (reward != 0).all()


def test_sdc_gain_sets_the_curriculum_factor_of_r_p():
    """sdc_gain (ours; eq. 24's 20 by default) is the factor's gain: 1 - exp(-G tau)."""
    from rlp_perception_pkg.reward import RewardParams
    logits = np.array([-1.0, 0.0, 2.0])
    actions = np.zeros((3, 4), np.float32)
    actions[:, 3] = logits
    tau = sigmoid(logits)
    for gain in (20.0, 3.0):
        env = SPRVectorEnv(3, patterns=['circle'], tau_mode='policy', seed=5, sdc_gain=gain)
        env.reset(options={'seeds': [7, 7, 7]})
        env.step(actions)
        np.testing.assert_allclose(env.reward_fn.rp_scale, 1 - np.exp(-gain * tau), rtol=1e-6)
        np.testing.assert_allclose(env.reward_fn.rp_scale, sdc_scale(tau, RewardParams(sdc_gain=gain)))
        env.close()
    assert 1 - np.exp(-3.0 * tau[0]) < 0.6 < sdc_scale(tau[0])   # tau 0.27: 0.56 against 0.995
    # the trainer's env takes the gain from the run's config
    from rlp_policy_pkg.config import Config
    from rlp_policy_pkg.curricula import Curriculum
    from rlp_policy_pkg.trainer import make_env
    env = make_env('spr', Config(sdc_gain=3.0), 2, Curriculum('sdc', 100))
    assert env.reward_fn.params.sdc_gain == 3.0
    env.close()
    with pytest.raises(ValueError, match='sdc_gain'):
        Config(sdc_gain=0.0).validate()


def test_sdc_episode_end_returns_the_next_tau_step():
    env = SPRVectorEnv(2, tau_mode='policy', max_steps=4, seed=1)
    env.reset()
    env.step(zeros(2))                                     # the tau step
    for _ in range(3):
        obs, _, terminated, truncated, info = env.step(zeros(2))
        assert not (terminated | truncated).any()
    obs, reward, terminated, truncated, info = env.step(zeros(2))
    assert truncated.all() and not terminated.any()
    assert info['tau_step'].all() and not obs.any()        # next episode's blank tau step
    assert info['final_obs'].any() and (info['episode']['l'] == 4).all()
    np.testing.assert_allclose(info['episode']['tau'], 0.5)   # sigmoid(0)


def test_same_step_autoreset_returns_the_next_first_frame():
    env = SPRVectorEnv(2, max_steps=5, seed=2)
    env.reset()
    total = np.zeros(2)
    for _ in range(4):
        _, reward, terminated, truncated, _ = env.step(zeros(2))
        total += reward
        assert not (terminated | truncated).any()
    obs, reward, terminated, truncated, info = env.step(zeros(2))
    total += reward
    assert truncated.all() and not terminated.any()
    assert info['_episode'].all() and info['_final_obs'].all()
    assert (info['episode']['l'] == 5).all()
    assert list(info['episode']['ended_by']) == ['cap', 'cap']
    np.testing.assert_allclose(info['episode']['r'], total, rtol=1e-5)
    assert red_pixels(info['final_obs']).all()             # last frame of the old episode
    assert not red_pixels(obs).any()                       # first frame of the new one
    assert info['episode_start'].all()
    assert info['final_state'].shape == (2, 25)


def test_laser_off_the_board_terminates_with_the_penalty():
    env = SPRVectorEnv(1, seed=0)
    env.reset()
    away = np.array([[0.0, 4.0, 4.0, 0.0]], np.float32)   # up and left, off the board
    for frame in range(200):
        obs, reward, terminated, truncated, info = env.step(away)
        if terminated[0]:
            break
    assert terminated[0] and not truncated[0]
    assert reward[0] < 0                                   # r^- = -1 dominates
    assert info['episode']['l'][0] == frame + 1 < 40       # before the miss limit could
    assert info['episode']['ended_by'][0] == 'off_plane'


def test_miss_limit_terminates_and_time_limit_truncates():
    env = SPRVectorEnv(1, seed=0)                          # standing still: misses only
    env.reset()
    for frame in range(1, 42):
        _, _, terminated, truncated, info = env.step(zeros(1))
        if terminated[0]:
            break
    assert frame == 41 and terminated[0] and not truncated[0]   # miss > 40
    assert info['episode']['ended_by'][0] == 'miss_limit'

    env = SPRVectorEnv(1, seed=0, max_steps=10)
    env.reset()
    flags = [env.step(zeros(1))[2:4] for _ in range(10)]
    assert not any(t[0] or u[0] for t, u in flags[:-1])
    assert flags[-1][1][0] and not flags[-1][0][0]


def test_autoreset_false_freezes_ended_envs():
    env = SPRVectorEnv(2, seed=0, max_steps=3, autoreset=False)
    env.reset()
    for _ in range(3):
        obs, *_ = env.step(zeros(2))
    again, reward, terminated, truncated, _ = env.step(np.full((2, 4), 4, np.float32))
    np.testing.assert_array_equal(again, obs)
    assert not reward.any() and not (terminated | truncated).any()


def test_same_seed_same_observations_other_seed_other_scenes():
    rng = np.random.default_rng(0)
    actions = rng.normal(0, 3, (6, 4, 4)).astype(np.float32)

    def rollout(seed):
        env = SPRVectorEnv(4, tau=1.0, seed=seed)
        frames = [env.reset()[0]]
        frames += [env.step(a)[0] for a in actions]
        return np.stack(frames), [s.seed for s in env.world.scenes]

    a, seeds_a = rollout(3)
    b, seeds_b = rollout(3)
    c, seeds_c = rollout(4)
    np.testing.assert_array_equal(a, b)
    assert seeds_a == seeds_b and seeds_a != seeds_c
    assert not np.array_equal(a[0], c[0])
    assert len(set(seeds_a)) == 4                          # every env has its own stream


def test_action_moves_the_dot_where_ik_aims_it():
    env = SPRVectorEnv(2, patterns=['circle'], tau=1.0, seed=9)
    env.reset()
    scenes = env.world.scenes

    def laser_point_base(info):
        return np.array([world_to_base(info['state'][i, 22:25], s.base_position, s.base_yaw)
                         for i, s in enumerate(scenes)])

    _, _, _, _, info = env.step(zeros(2))
    before, xd_before = laser_point_base(info), env.xd.copy()
    move = np.array([[0.0, -4.0, 2.0, 0.0], [0.0, 3.0, -4.0, 0.0]], np.float32)
    for _ in range(4):
        env.step(move)
    for _ in range(3):                                     # let the joints settle
        _, _, terminated, truncated, info = env.step(zeros(2))
    assert not (terminated | truncated).any()
    after = laser_point_base(info)
    np.testing.assert_allclose(env.xd - xd_before, 4 * ETA * move[:, :3], atol=1e-12)
    for i in range(2):
        # the tilt origin, x^d and the dot are on one line (IK), within 1 mm at the board
        beam = after[i] - K.TILT_ORIGIN
        aim = env.xd[i] - K.TILT_ORIGIN
        miss = np.linalg.norm(np.cross(beam, aim / np.linalg.norm(aim)))
        assert miss < 1e-3
        # and the dot moved the way x^d was commanded (y, z in rlp_base)
        moved, commanded = (after[i] - before[i])[1:], 4 * ETA * move[i, 1:3]
        cos = moved @ commanded / (np.linalg.norm(moved) * np.linalg.norm(commanded))
        assert cos > 0.95
        assert 0.7 < np.linalg.norm(moved) / np.linalg.norm(commanded) < 1.4


def test_next_pixel_is_the_remaining_pattern_pixel_nearest_the_laser():
    masks = np.zeros((3, 8, 8), np.uint8)
    masks[0, 2, 5] = masks[0, 6, 1] = 1          # env 0: two pattern pixels, (x=5, y=2) is nearer
    masks[1, 3, 3] = 1                           # env 1: the laser is unseen
    points = np.array([[4.0, 1.0], [np.nan, np.nan], [2.0, 2.0]])    # env 2: no pattern left
    out = nearest_pixels(masks, points)
    np.testing.assert_array_equal(out[0], [5, 2])
    assert np.isnan(out[1:]).all()
    env = SPRVectorEnv(2, tau=0.0, seed=0, next_pixel=True)
    _, info = env.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = env.step(zeros(2))
    nxt, laser = info['next_pixel'], info['laser_pixel']
    ok = np.isfinite(laser).all(1)
    assert ok.any()
    for i in np.flatnonzero(ok):          # on the env's remaining pattern, and none nearer
        x, y = nxt[i].astype(int)
        ys, xs = np.nonzero(env.prr.pattern[i])
        assert env.prr.pattern[i][y, x] > 0
        d = (xs - laser[i, 0]) ** 2 + (ys - laser[i, 1]) ** 2
        assert (x - laser[i, 0]) ** 2 + (y - laser[i, 1]) ** 2 == pytest.approx(d.min())
