"""How fast a policy moves the laser: mean |dx| a frame (issue 14).

    python results/action_speed_probe.py servo rl /work/runs/sdc_kp_cte/checkpoint.pt

For each policy (a name the evaluation CLI takes, or a checkpoint), 20 scenes at tau = 1 with
mean actions: the mean length of the position part of the action over the first 120 frames,
each axis clipped to +-4 as the env clips it (1 unit = 2.5 mm), counting only the frames of
episodes still running, and how many frames that is (of 20 x 120); over the same frames, the
mean SPR reward a frame and the share of frames that reduce (cover at least one pattern pixel,
the condition of the combo and miss terms).
"""
import argparse

import numpy as np

from rlp_policy_pkg.policies import load_policy
from rlp_policy_pkg.vector_env import SPRVectorEnv

SCENES, FRAMES, SEED = 20, 120, 5


def action_speed(name):
    policy = load_policy(name)
    env = SPRVectorEnv(SCENES, tau=1.0, seed=SEED)
    try:
        obs, info = env.reset(seed=SEED)
        policy.reset(SCENES)
        alive = np.ones(SCENES, bool)
        lengths, rewards, reduced = [], [], []
        for _ in range(FRAMES):
            action = policy.act(obs, info)
            lengths.append(np.linalg.norm(np.clip(action[:, :3], -4, 4), axis=1)[alive])
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(np.asarray(reward)[alive])
            reduced.append((env.reward_fn.combo > 0)[alive])
            alive &= ~(terminated | truncated)
    finally:
        env.close()
    lengths = np.concatenate(lengths)
    return lengths.mean(), len(lengths), np.concatenate(rewards).mean(), np.concatenate(reduced).mean()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('policies', nargs='+', help='servo, rl, or checkpoint paths')
    for name in p.parse_args().policies:
        speed, frames, reward, reduced = action_speed(name)
        print(f'{name}: mean |dx| {speed:.2f} units a frame over {frames} of {SCENES * FRAMES} '
              f'frames; reward {reward:.3f} a frame, {reduced:.0%} of frames reduce')


if __name__ == '__main__':
    main()
