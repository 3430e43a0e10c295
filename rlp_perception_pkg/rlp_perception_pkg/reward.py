"""The SPR reward (paper eqs 17-22), its SDC form (eqs 23-24) and episode bookkeeping.

Per step t -> t+1, from PRR's pixel counts:

  e   = (laser_px - overlap_px + eps) / (laser_px + eps)
        laser_px = sum B_{t+1}^laser, overlap_px = sum(B_t^pattern AND B_{t+1}^laser)
  r_p = exp(-3 e)                        (SDC: r_p * (1 - exp(-20 tau)))
  r_c = exp(-5 / (combo + eps))
  r_m = exp(-5 miss)
  r   = 0.7 r_p + 0.15 r_c + 0.15 r_m  + r^-,  r^- = -1 if the laser is not on the plane

combo and miss enter the reward as they stand before the step, then are updated
(Algorithm 2 computes the reward on line 13 and updates the counts on lines 14-17): a
step that covers at least one pattern pixel is a reduction (combo + 1, miss = 0),
any other step is a miss (miss + 1, combo = 0).

tau is the episode's randomization level in 0..1 (the sigmoid of the policy's tau
action), given to reset(); without it r_p is not scaled.

An episode is terminated when the laser is not on the plane or miss exceeds 40, and
truncated after 256 steps; the two flags are independent, as in Gymnasium.

The reward ablation of the paper's Fig. 16 (`reward_params(terms)`) keeps the sub-rewards a
name lists, with the paper's weights (section V-B): 'pr_cb_ms' the full reward, 'pr_cb'
{0.7, 0.3, 0} without r_m, 'pr' {1, 0, 0} r_p alone; each set sums to 1, so the best step is
worth 1 in all three. r^- and the episode ends stay the same in all three.
"""
from dataclasses import dataclass, replace

import numpy as np

from rlp_description.episodes import EPISODE_FRAMES


@dataclass(frozen=True)
class RewardParams:
    w_p: float = 0.7              # eq 22
    w_c: float = 0.15
    w_m: float = 0.15
    eps: float = 1e-6
    off_plane_penalty: float = -1.0
    miss_limit: int = 40          # terminated when miss > this
    max_steps: int = EPISODE_FRAMES  # truncated when this many steps are done
    sdc_gain: float = 20.0        # eq 24

    def combine(self, r_p, r_c, r_m, penalty):
        """Eq. 22 with these weights, plus r^-: the reward of a step from its terms."""
        return self.w_p * r_p + self.w_c * r_c + self.w_m * r_m + penalty


# (w_p, w_c, w_m) of each reward ablation (Fig. 16)
REWARD_TERMS = {'pr_cb_ms': (0.7, 0.15, 0.15),   # eq. 22
                'pr_cb': (0.7, 0.3, 0.0),        # section V-B
                'pr': (1.0, 0.0, 0.0)}           # section V-B


def reward_params(terms='pr_cb_ms', **overrides):
    """RewardParams with the weights of the named ablation (REWARD_TERMS)."""
    if terms not in REWARD_TERMS:
        raise ValueError(f'reward must be one of {sorted(REWARD_TERMS)}, got {terms!r}')
    w_p, w_c, w_m = REWARD_TERMS[terms]
    return replace(RewardParams(**overrides), w_p=w_p, w_c=w_c, w_m=w_m)


def spr_terms(laser_px, overlap_px, combo, miss, params=RewardParams()):
    """e, r_p, r_c, r_m of eqs 17, 19-21 (scalars or arrays), without the SDC factor."""
    eps = params.eps
    laser_px = np.asarray(laser_px, np.float64)
    e = (laser_px - overlap_px + eps) / (laser_px + eps)
    r_p = np.exp(-3.0 * e)
    r_c = np.exp(-5.0 / (np.asarray(combo, np.float64) + eps))
    r_m = np.exp(-5.0 * np.asarray(miss, np.float64))
    return e, r_p, r_c, r_m


def sdc_scale(tau, params=RewardParams()):
    """1 - exp(-20 tau): the factor eqs 23-24 put on r_p for randomization level tau."""
    return 1.0 - np.exp(-params.sdc_gain * np.asarray(tau, np.float64))


@dataclass
class RewardStep:
    """One step of N environments (arrays of length N)."""

    reward: np.ndarray      # r_{t+1} + r^-
    e: np.ndarray
    r_p: np.ndarray         # with the SDC factor applied where the episode has one
    r_c: np.ndarray
    r_m: np.ndarray
    penalty: np.ndarray     # r^-: 0 or off_plane_penalty
    reduced: np.ndarray     # bool: at least one pattern pixel under the new laser
    combo: np.ndarray       # counts after this step
    miss: np.ndarray
    terminated: np.ndarray  # bool: off_plane | missed_out
    truncated: np.ndarray   # bool: the frame limit (max_steps) is reached
    off_plane: np.ndarray   # bool: the laser is not on the plane
    missed_out: np.ndarray  # bool: more than miss_limit steps running without reduction

    def ended_by(self):
        """(N,) why each episode ends at this step: 'off_plane', 'miss_limit', 'cap' (the
        frame limit; a termination in the same step counts first) or '' where it goes on."""
        return np.select([self.off_plane, self.missed_out, self.truncated],
                         ['off_plane', 'miss_limit', 'cap'], '')


class SPRReward:
    """Reward and episode bookkeeping for num_envs environments (1 for the node).

    reset(env_ids, tau) starts episodes; step(laser_px, overlap_px) takes PRR's counts
    for all environments and returns a RewardStep. The laser is on the plane when
    laser_px > 0 (PRR's laser mask is already cut to the plane).
    """

    def __init__(self, num_envs=1, params=RewardParams()):
        self.num_envs = num_envs
        self.params = params
        self.combo = np.zeros(num_envs, np.int64)
        self.miss = np.zeros(num_envs, np.int64)
        self.steps = np.zeros(num_envs, np.int64)
        self.rp_scale = np.ones(num_envs)
        # r_c and r_m depend on integer counts only: look them up (a step costs a few
        # microseconds per numpy call, so fewer calls matter for the single-env node).
        # Counts past the table (possible only if a finished episode is stepped on)
        # use its last entry.
        counts = np.arange(params.max_steps + 2)
        _, _, self._r_c, self._r_m = spr_terms(0, 0, counts, counts, params)

    def reset(self, env_ids=None, tau=None):
        """Start episodes of env_ids (all if None). tau (scalar or per env, in 0..1) is
        the SDC randomization level of the episode; None means no SDC factor."""
        ids = slice(None) if env_ids is None else np.atleast_1d(env_ids)
        # Fresh arrays: the last RewardStep holds the old ones.
        self.combo, self.miss, self.steps = self.combo.copy(), self.miss.copy(), self.steps.copy()
        self.combo[ids] = 0
        self.miss[ids] = 0
        self.steps[ids] = 0
        self.rp_scale[ids] = 1.0 if tau is None else sdc_scale(tau, self.params)

    def step(self, laser_px, overlap_px):
        """Reward and flags for all envs from PRR's laser_px and overlap_px (length N)."""
        p = self.params
        laser = np.asarray(laser_px, np.float64)
        e = (laser - overlap_px + p.eps) / (laser + p.eps)
        r_p = np.exp(-3.0 * e) * self.rp_scale
        last = len(self._r_c) - 1
        r_c = self._r_c[np.minimum(self.combo, last)]
        r_m = self._r_m[np.minimum(self.miss, last)]
        off_plane = laser == 0
        penalty = off_plane * p.off_plane_penalty
        reward = p.combine(r_p, r_c, r_m, penalty)
        reduced = np.asarray(overlap_px) > 0
        self.combo = (self.combo + 1) * reduced
        self.miss = (self.miss + 1) * ~reduced
        self.steps = self.steps + 1
        missed_out = self.miss > p.miss_limit
        terminated = off_plane | missed_out
        truncated = self.steps >= p.max_steps
        return RewardStep(reward, e, r_p, r_c, r_m, penalty, reduced, self.combo, self.miss,
                          terminated, truncated, off_plane, missed_out)
