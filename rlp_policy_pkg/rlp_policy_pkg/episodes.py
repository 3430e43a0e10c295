"""Running policies through episodes of the batched env, and what one episode measured.

    jobs = [(pattern, episode, episode_seed(pattern, episode)) for ...]
    episodes = run_episodes(policy, jobs, tau)          # -> [Episode]

Every job runs deterministically from its scene seed, so every policy meets the same scenes.
Per episode: the remaining ratio lambda (paper eq. 25) from the PRR image and from ground
truth, the Hausdorff distance in pixels between the initial pattern's pixels and the
laser centroids of the path (inf for an empty path), and the dot's speed on the image.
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
    last_pixel = np.full((n, 2), np.nan)
    steps, stepped = np.zeros(n), np.zeros(n, int)

    def record(obs, info, live):
        for i in np.nonzero(live & ~info['tau_step'])[0]:
            if first[i] is None:          # the first real frame of the episode
                first[i] = obs[i].transpose(1, 2, 0).copy()
                pattern_mask[i] = env.initial_pattern[i].copy()
            x, y = info['laser_pixel'][i]
            if math.isfinite(x) and math.isfinite(y):
                paths[i].append((float(x), float(y)))
                if np.isfinite(last_pixel[i]).all():
                    steps[i] += math.hypot(x - last_pixel[i, 0], y - last_pixel[i, 1])
                    stepped[i] += 1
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
        done |= ended
        if progress is not None and ended.any():
            progress.update(int(ended.sum()))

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
            speed=float(steps[i] / stepped[i]) if stepped[i] else math.nan))
    return out
