"""How fast a policy moves the laser: mean |dx| a frame (issue 14).

    python results/action_speed_probe.py servo rl /work/runs/sdc_kp_cte/checkpoint.pt

For each policy (a name the evaluation CLI takes, or a checkpoint), 20 scenes at tau = 1 with
mean actions: the mean length of the position part of the action over the first 120 frames,
each axis clipped to +-4 as the env clips it (1 unit = 2.5 mm), counting only the frames of
episodes still running, and how many frames that is (of 20 x 120); over the same frames, the
mean SPR reward a frame and the share of frames that reduce (cover at least one pattern pixel,
the condition of the combo and miss terms).

The dot's speed on the image (px a frame, where it is seen in two frames running) is what
covers the pattern: the position part of an action also moves the target along the beam,
which does not move the dot. With the servo's dot speed as the reference (it is probed
first), each policy also gets its speed floor: the learned mean remaining ratio at tau = 1
that even a perfect path would leave at that speed. Per pattern that is
max(0, 1 - 256 frames x (speed / servo speed) / the servo's mean episode length), the
servo's lengths read from its evaluation (SERVO_EVAL, 50 episodes a pattern), where it covers
nearly everything (0.011) at full speed: a pattern it takes 250 frames to cover cannot be
covered in 256 at 60 % of that speed.
"""
import argparse
import csv
import os

import numpy as np

from rlp_description.episodes import EPISODE_FRAMES
from rlp_policy_pkg.episodes import DotSpeed
from rlp_policy_pkg.policies import load_policy
from rlp_policy_pkg.vector_env import SPRVectorEnv

SCENES, FRAMES, SEED = 20, 120, 5
SERVO_EVAL = os.path.join(os.path.dirname(__file__), 'servo_baseline', 'eval_per_pattern.csv')


def action_speed(name):
    policy = load_policy(name)
    env = SPRVectorEnv(SCENES, tau=1.0, seed=SEED)
    try:
        obs, info = env.reset(seed=SEED)
        policy.reset(SCENES)
        alive = np.ones(SCENES, bool)
        lengths, rewards, reduced = [], [], []
        speed = DotSpeed(SCENES)
        for _ in range(FRAMES):
            action = policy.act(obs, info)
            lengths.append(np.linalg.norm(np.clip(action[:, :3], -4, 4), axis=1)[alive])
            before = info['laser_pixel']
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(np.asarray(reward)[alive])
            reduced.append((env.reward_fn.combo > 0)[alive])
            alive &= ~(terminated | truncated)
            speed.add(before, info['laser_pixel'], alive)
    finally:
        env.close()
    lengths = np.concatenate(lengths)
    return (lengths.mean(), len(lengths), np.concatenate(rewards).mean(),
            np.concatenate(reduced).mean(), speed.pooled())


def servo_lengths(path=SERVO_EVAL):
    """The servo's mean episode length on each learned pattern at tau = 1."""
    with open(path) as f:
        return [float(r['length']) for r in csv.DictReader(f)
                if r['learned'] == 'True' and float(r['tau']) == 1.0]


def speed_floor(ratio, lengths):
    """The learned mean remaining ratio a perfect path leaves at `ratio` of the servo's speed."""
    return float(np.mean([max(0.0, 1.0 - EPISODE_FRAMES * ratio / n) for n in lengths]))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('policies', nargs='+', help='rl or checkpoint paths (servo is probed first)')
    names = ['servo'] + [n for n in p.parse_args().policies if n != 'servo']
    lengths, servo_speed = servo_lengths(), None
    for name in names:
        speed, frames, reward, reduced, pixels = action_speed(name)
        servo_speed = servo_speed or pixels
        print(f'{name}: mean |dx| {speed:.2f} units a frame over {frames} of {SCENES * FRAMES} '
              f'frames; reward {reward:.3f} a frame, {reduced:.0%} of frames reduce; the dot '
              f'{pixels:.2f} px a frame, {pixels / servo_speed:.0%} of the servo\'s, speed floor '
              f'{speed_floor(pixels / servo_speed, lengths):.3f}')


if __name__ == '__main__':
    main()
