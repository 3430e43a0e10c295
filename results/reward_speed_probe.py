"""Does the SPR reward pay for speed? The servo at a fraction of its speed, scored by each reward.

    python results/reward_speed_probe.py --out results/reward_speed      # about 2.5 min on a core

The from-scratch actors leave the dense patterns because they move the dot slowly
(action_speed_probe.py). This asks whether the reward tells them to hurry, with no training at
all: the servo traces every learned pattern at tau = 1 (the same seeded scenes as the evaluation
CLI) with its moves scaled by k (k = 1 is its own speed; the servo is told the moves that ran,
so its image Jacobian stays right). For each k it records the dot's speed, the ground-truth
remaining ratio at the end, the episode length and, for each reward of the ablation (pr_cb_ms,
pr_cb, pr), the discounted return from the first frame (gamma = 0.99, as PPO values an episode)
that reward pays for those very episodes. A reward whose return falls as k rises pays PPO to be
slow, whatever that leaves at 256 frames.

The returns stop at the episode's end, also where 256 frames truncate it; PPO's bootstrap there
would add the value of going on, which only favours the slow traces more.
"""
import argparse
import csv
import math
import os

import numpy as np
from tqdm import tqdm

from rlp_perception_pkg.reward import REWARD_TERMS, reward_params
from rlp_policy_pkg.episodes import DotSpeed, episode_seed
from rlp_policy_pkg.servo import Servo
from rlp_policy_pkg.vector_env import SPRVectorEnv
from rlp_sim_pkg.patterns import LEARNED

GAMMA = 0.99
SPEEDS = (0.25, 0.5, 0.75, 1.0)


class _RecordedReward:
    """The env's SPRReward, keeping each step's terms so every reward's weights can be applied."""

    def __init__(self, reward_fn):
        self._fn = reward_fn
        self.last = None

    def step(self, laser_px, overlap_px):
        self.last = self._fn.step(laser_px, overlap_px)
        return self.last

    def __getattr__(self, name):
        return getattr(self._fn, name)


def step_rewards(step, terms):
    """The reward (N,) that the ablation `terms` pays for one recorded RewardStep."""
    return reward_params(terms).combine(step.r_p, step.r_c, step.r_m, step.penalty)


def trace(k, episodes=10, patterns=LEARNED, max_steps=None):
    """The servo at k times its speed through `episodes` scenes of each pattern -> dict of (N,)."""
    jobs = [(p, e, episode_seed(p, e)) for p in patterns for e in range(episodes)]
    n = len(jobs)
    kwargs = {} if max_steps is None else {'max_steps': max_steps}
    env = SPRVectorEnv(n, patterns=[j[0] for j in jobs], tau=1.0, autoreset=False, **kwargs)
    env.reward_fn = recorder = _RecordedReward(env.reward_fn)
    servo = Servo()
    try:
        obs, info = env.reset(options={'patterns': [j[0] for j in jobs],
                                       'seeds': [j[2] for j in jobs], 'tau': 1.0})
        servo.reset(n)
        live = np.ones(n, bool)
        returns = {terms: np.zeros(n) for terms in REWARD_TERMS}
        discount = np.ones(n)
        length, speed = np.zeros(n, int), DotSpeed(n)
        remaining = np.ones(n)
        with tqdm(total=env.max_steps, desc=f'k={k:g}', leave=False) as bar:
            while live.any():
                action = servo.act(obs, info)
                # the probing moves measure the Jacobian and run as they are
                scaled = ~servo.probing()
                action[scaled, 1:3] *= k
                servo.executed(action, scaled)
                before = info['laser_pixel'].copy()
                obs, _, terminated, truncated, info = env.step(action)
                for terms in REWARD_TERMS:
                    returns[terms] += np.where(live, discount * step_rewards(recorder.last, terms), 0.0)
                discount *= GAMMA
                length += live
                speed.add(before, info['laser_pixel'], live)
                ended = live & (terminated | truncated)
                remaining[ended] = info['remaining_gt'][ended]
                live &= ~ended
                bar.update(1)
    finally:
        env.close()
    return {'speed': speed.per_episode(),
            'remaining': remaining, 'length': length,
            **{f'return_{terms}': r for terms, r in returns.items()}}


def summarize(k, result):
    row = {'k': k}
    row.update({name: float(np.nanmean(values)) for name, values in result.items()})
    return row


def plot(rows, path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    speed = [r['speed'] for r in rows]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    left.plot(speed, [r['remaining'] for r in rows], 'o-k')
    left.set(xlabel='dot speed, px a frame', ylabel='learned remaining ratio at tau = 1',
             title='what the speed leaves', ylim=(0, None))
    for terms in REWARD_TERMS:
        returns = np.array([r[f'return_{terms}'] for r in rows])
        right.plot(speed, returns / returns[-1], 'o-', label=terms)
    right.axhline(1.0, color='0.7', lw=0.8)
    right.set(xlabel='dot speed, px a frame', ylabel="discounted return / the servo's own",
              title='what each reward pays for it')
    right.legend()
    fig.suptitle('The servo slowed down, scored by the SPR reward and its ablations')
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--episodes', type=int, default=10, help="scenes a pattern (default 10)")
    p.add_argument('--speeds', default=','.join(map(str, SPEEDS)),
                   help='fractions k of the servo\'s speed, comma-separated, the last the reference')
    p.add_argument('--out', default='results/reward_speed')
    args = p.parse_args()
    speeds = [float(s) for s in args.speeds.split(',')]
    if not speeds or any(not (0.0 < k <= 1.0) for k in speeds):
        p.error('--speeds: fractions in (0, 1], e.g. 0.5,1')
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for k in speeds:
        rows.append(summarize(k, trace(k, args.episodes)))
        r = rows[-1]
        print(f"k={k:g}: dot {r['speed']:.2f} px a frame, remaining {r['remaining']:.3f}, "
              f"{r['length']:.0f} frames; discounted return " +
              ', '.join(f"{t} {r[f'return_{t}']:.2f}" for t in REWARD_TERMS), flush=True)
    with open(os.path.join(args.out, 'reward_speed.csv'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows({key: (f'{v:.4f}' if isinstance(v, float) and math.isfinite(v) else v)
                     for key, v in r.items()} for r in rows)
    plot(rows, os.path.join(args.out, 'reward_speed.png'))
    print(f'wrote {args.out}/reward_speed.csv and reward_speed.png')


if __name__ == '__main__':
    main()
