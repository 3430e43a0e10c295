"""Running policies through episodes of the batched env, and what one episode measured.

    jobs = [(pattern, episode, episode_seed(pattern, episode)) for ...]
    episodes = run_episodes(policy, jobs, tau)          # -> [Episode]

Every job runs deterministically from its scene seed, so every policy meets the same scenes.
Per episode: the remaining ratio lambda (paper eq. 25) from the PRR image and from ground
truth, the Hausdorff distance in pixels between the initial pattern's pixels and the
laser centroids of the path (inf for an empty path), the dot's speed on the image, and why
the episode ended.
"""
import math
import zlib
from dataclasses import dataclass

import numpy as np

from rlp_perception_pkg.metrics import hausdorff_distance, mask_points
from rlp_sim_pkg.patterns import PATTERNS

from .vector_env import SPRVectorEnv


@dataclass
class Episode:
    """One evaluated episode: of run_episodes here, or of the demo on the ROS graph (which
    has no ground truth and no reward: NaN there)."""
    policy: str
    tau: float
    pattern: str
    learned: bool
    episode: int
    seed: int
    remaining_gt: float
    remaining_prr: float
    hausdorff: float
    length: int
    reward: float
    path: np.ndarray = None           # (M, 2) laser centroids, pixels
    first_image: np.ndarray = None    # H x W x 3: the initial I_reduce
    last_image: np.ndarray = None     # H x W x 3: the final I_reduce
    # px a frame: the dot's mean step on the image over the frames it is seen in and in the
    # one before (NaN if never); at 256 frames an episode, what can be covered at all
    speed: float = math.nan
    # why it ended: 'cap' (all 256 frames), 'miss_limit' (more than 40 frames running with no
    # pattern under the dot: it strayed, or nothing is left), 'off_plane' (the dot left the
    # plane); '' where unknown (the demo)
    ended_by: str = ''


class DotSpeed:
    """The dot's mean step on the image, px a frame, for each of N episodes run side by side.

    A step counts where the dot is seen in the frames at both of its ends; the evaluation, the
    speed probe and the reward-speed probe all measure speed this way.
    """

    def __init__(self, n):
        self.total = np.zeros(n)
        self.steps = np.zeros(n, int)

    def add(self, before, after, live):
        """One frame each: the dot's pixels (N, 2) before and after it (NaN where unseen)."""
        move = np.linalg.norm(np.asarray(after, float) - np.asarray(before, float), axis=1)
        counted = np.asarray(live, bool) & np.isfinite(move)
        self.total[counted] += move[counted]
        self.steps += counted

    def per_episode(self):
        """(N,) the mean step of each episode, NaN for one whose dot never moved in sight."""
        return np.where(self.steps > 0, self.total / np.maximum(self.steps, 1), np.nan)

    def pooled(self):
        """The mean over every counted step of all N episodes (NaN if none)."""
        steps = self.steps.sum()
        return float(self.total.sum() / steps) if steps else math.nan


def episode_seed(pattern, episode, base_seed=0):
    """The scene seed of (pattern, episode): the same for every policy and tau."""
    return (zlib.crc32(pattern.encode()) + 7919 * int(episode) + 1_000_003 * int(base_seed)) \
        % 2 ** 31


def is_learned(pattern):
    return pattern in PATTERNS and PATTERNS[pattern].learned


def run_episodes(policy, jobs, tau, num_envs=50, keep_images=lambda job: False,
                 renderer='fast', progress=None):
    """Run (pattern, episode, seed) jobs at level tau, num_envs at a time -> [Episode]."""
    results = []
    env = None
    tau_mode = 'policy' if policy.uses_tau_step else 'fixed'
    for start in range(0, len(jobs), num_envs):
        chunk = jobs[start:start + num_envs]
        if env is None or env.num_envs != len(chunk):
            if env is not None:
                env.close()
            env = SPRVectorEnv(len(chunk), patterns=[j[0] for j in chunk], tau=tau,
                               tau_mode=tau_mode, renderer=renderer, autoreset=False)
        results += _run_chunk(env, policy, chunk, tau, keep_images, progress)
    if env is not None:
        env.close()
    return results


def _run_chunk(env, policy, chunk, tau, keep_images, progress):
    n = len(chunk)
    obs, info = env.reset(options={'patterns': [j[0] for j in chunk],
                                   'seeds': [j[2] for j in chunk], 'tau': float(tau)})
    policy.reset(n)
    paths = [[] for _ in range(n)]
    first = [None] * n
    pattern_mask = [None] * n
    done = np.zeros(n, bool)
    length = np.zeros(n, int)
    reward = np.zeros(n)
    remaining = {'gt': np.ones(n), 'prr': np.ones(n)}
    ended_by = np.full(n, '', object)
    last_pixel = np.full((n, 2), np.nan)
    speed = DotSpeed(n)

    def record(obs, info, live):
        real = live & ~info['tau_step']
        speed.add(last_pixel, info['laser_pixel'], real)
        for i in np.nonzero(real)[0]:
            if first[i] is None:          # the first real frame of the episode
                first[i] = obs[i].transpose(1, 2, 0).copy()
                pattern_mask[i] = env.initial_pattern[i].copy()
            x, y = info['laser_pixel'][i]
            if math.isfinite(x) and math.isfinite(y):
                paths[i].append((float(x), float(y)))
            last_pixel[i] = x, y

    record(obs, info, ~done)
    while not done.all():
        actions = policy.act(obs, info)
        frame = ~info['tau_step']             # the tau step is no frame of the episode
        obs, r, terminated, truncated, info = env.step(actions)
        live = ~done
        reward += np.where(live, r, 0.0)
        length += live & frame
        record(obs, info, live)
        ended = live & (terminated | truncated)
        remaining['gt'][ended] = info['remaining_gt'][ended]
        remaining['prr'][ended] = info['remaining_prr'][ended]
        ended_by[ended] = info['episode']['ended_by'][ended]
        done |= ended
        if progress is not None and ended.any():
            progress.update(int(ended.sum()))

    speeds = speed.per_episode()
    out = []
    for i, (pattern, ep, seed) in enumerate(chunk):
        path = np.asarray(paths[i], np.float64).reshape(-1, 2)
        keep = keep_images((pattern, ep, seed))
        out.append(Episode(
            policy.name, float(env.episode_tau[i]), pattern, is_learned(pattern), ep, seed,
            float(remaining['gt'][i]), float(remaining['prr'][i]),
            hausdorff_distance(mask_points(pattern_mask[i]), path), int(length[i]),
            float(reward[i]), path if keep else None, first[i] if keep else None,
            obs[i].transpose(1, 2, 0).copy() if keep else None,
            speed=float(speeds[i]), ended_by=str(ended_by[i])))
    return out
