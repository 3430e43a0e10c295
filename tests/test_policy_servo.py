"""The servo baseline: Broyden's update, the measured image Jacobian, tracing the circle,
and that it runs on the observation alone (no privileged state)."""
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('rlp_sim_pkg', 'rlp_perception_pkg', 'rlp_policy_pkg'):
    sys.path.insert(0, str(ROOT / pkg))

from rlp_policy_pkg.actions import ETA  # noqa: E402
from rlp_policy_pkg.policies import ServoPolicy, load_policy  # noqa: E402
from rlp_policy_pkg.servo import Servo, _Track  # noqa: E402
from rlp_policy_pkg.vector_env import SPRVectorEnv  # noqa: E402
from rlp_description import kinematics as K  # noqa: E402
from rlp_sim_pkg.geometry import base_to_world  # noqa: E402
from rlp_sim_pkg.geometry import ray_plane  # noqa: E402

OBS_KEYS = ('episode_start', 'tau_step')     # all a policy may read besides the image


def run_episode(policy, env, options=None, info_filter=None, frames=None):
    """One episode per env (no autoreset); returns final info and the actions taken."""
    obs, info = env.reset(options=options)
    policy.reset(env.num_envs)
    done = np.zeros(env.num_envs, bool)
    taken = []
    while not done.all() and (frames is None or len(taken) < frames):
        actions = policy.act(obs, info if info_filter is None else info_filter(info))
        taken.append(actions)
        obs, _, terminated, truncated, info = env.step(actions)
        done |= terminated | truncated
    return info, np.array(taken)


def test_broyden_update_converges_to_a_linear_map():
    servo = Servo()
    track = _Track(jacobian=np.array([[1.0, 0.0], [0.0, 1.0]]))
    true = np.array([[0.25, -0.05], [0.04, -0.3]])
    rng = np.random.default_rng(0)
    for _ in range(60):
        du = rng.uniform(-4, 4, 2)
        servo._broyden(track, true @ du, du)
    np.testing.assert_allclose(track.jacobian, true, atol=1e-3)


def test_probing_and_executed_moves():
    """What DAgger needs: which envs still probe, and telling Broyden the move that ran."""
    servo = Servo()
    servo.reset(3)
    servo.tracks[0].jacobian = np.eye(2)                     # measured, no move yet
    servo.tracks[1].jacobian = np.eye(2)
    servo.tracks[1].last_u = np.array([1.0, 2.0])            # measured, moved
    np.testing.assert_array_equal(servo.probing(), [False, False, True])
    actions = np.arange(12, dtype=np.float32).reshape(3, 4)
    servo.tracks[2].last_u = np.array([-4.0, 0.0])           # a probing move
    servo.executed(actions, np.array([True, True, False]))
    assert servo.tracks[0].last_u is None                    # nothing to correct
    np.testing.assert_array_equal(servo.tracks[1].last_u, [5.0, 6.0])
    assert servo.tracks[1].last_u.dtype == np.float64
    np.testing.assert_array_equal(servo.tracks[2].last_u, [-4.0, 0.0])   # not in the mask


def test_probing_measures_the_image_jacobian_of_the_dot():
    env = SPRVectorEnv(1, patterns=['circle'], tau=1.0, autoreset=False, seed=4)
    policy = ServoPolicy()
    run_episode(policy, env, frames=8)               # laser on, probes, first moves
    scene = env.world.scenes[0]
    estimate = policy.servo.tracks[0].jacobian

    def dot_pixel(xd):       # where the beam through x^d meets the board, in pixels
        origin = base_to_world(K.TILT_ORIGIN, scene.base_position, scene.base_yaw)
        aim = base_to_world(xd, scene.base_position, scene.base_yaw) - origin
        _, hit = ray_plane(origin, aim / np.linalg.norm(aim), scene.board_position,
                           scene.board_rotation[:, 2])
        return scene.project(hit)[0]

    xd = env.xd[0]
    true = np.stack([(dot_pixel(xd + [0, ETA, 0]) - dot_pixel(xd - [0, ETA, 0])) / 2,
                     (dot_pixel(xd + [0, 0, ETA]) - dot_pixel(xd - [0, 0, ETA])) / 2], axis=1)
    assert np.linalg.norm(estimate - true) < 0.3 * np.linalg.norm(true)


def test_servo_traces_the_circle_at_tau_0_within_256_frames():
    env = SPRVectorEnv(2, patterns=['circle'], tau=0.0, autoreset=False)
    info, actions = run_episode(load_policy('servo'), env, options={'seeds': [0, 1]})
    assert len(actions) <= 256
    assert (info['remaining_gt'] < 0.1).all()         # the goal is < 0.3
    assert (info['remaining_prr'] < 0.05).all()
    assert (np.abs(actions[..., 1:3]) <= 4.0 + 1e-6).all()   # within the action box


def test_servo_traces_in_uncalibrated_scenes():
    env = SPRVectorEnv(3, patterns=['circle', 'lemniscate', 'spark'], tau=1.0, autoreset=False)
    info, _ = run_episode(ServoPolicy(), env, options={
        'patterns': ['circle', 'lemniscate', 'spark'], 'seeds': [10, 11, 12]})
    assert (info['remaining_gt'] < 0.2).all()


def test_servo_needs_only_the_image_and_episode_flags():
    def only_flags(info):
        return {k: info[k] for k in OBS_KEYS}

    def masked(info):
        return None                     # policy_node's case: the image alone

    runs = []
    for info_filter in (None, only_flags, masked):
        env = SPRVectorEnv(1, patterns=['lemniscate'], tau=1.0, autoreset=False)
        runs.append(run_episode(ServoPolicy(), env, {'seeds': [3]}, info_filter, frames=60)[1])
    np.testing.assert_array_equal(runs[0], runs[1])
    np.testing.assert_array_equal(runs[0], runs[2])


def test_servo_answers_a_tau_step_with_a_zero_action():
    env = SPRVectorEnv(2, tau_mode='policy', autoreset=False)
    obs, info = env.reset()
    actions = ServoPolicy().act(obs, info)
    assert actions.shape == (2, 4) and actions.dtype == np.float32
    assert not actions.any()
