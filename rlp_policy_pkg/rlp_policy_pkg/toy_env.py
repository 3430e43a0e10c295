"""A tiny, fast stand-in for SPRVectorEnv with the same contract (tests and smoke runs).

A red dot moves by 2 px per unit of (dx, dy) on a grey 96 x 96 picture holding one black
target square; the reward is higher the closer the dot is. Leaving the picture ends the episode
with -1 (like losing the laser), a random early end stands in for the miss limit, and
`max_steps` frames truncate it. With tau_mode='policy' each episode starts with the SDC tau
step: a blank observation whose action's sigmoid(a[3]) sets the episode's tau (here: how far the
target may lie from the centre). Same-step autoreset, info['final_obs'], info['state'] (25-d),
info['tau'], info['tau_step'], info['episode'] / info['_episode'] as SPRVectorEnv has them.

layout='fixed' puts the goal 40 px right of where the dot starts, every episode: one constant
action is optimal, so PPO must learn it within a few thousand frames (the learner's guard
test in tests/test_policy_learns.py).
"""
import numpy as np
from gymnasium import spaces

from rlp_description.episodes import EPISODE_FRAMES
from rlp_sim_pkg.state import STATE_DIM


class ToyVectorEnv:
    metadata = {'autoreset_mode': 'same-step'}

    def __init__(self, num_envs, *, patterns=None, tau=0.0, tau_mode='fixed', seed=0,
                 renderer='fast', max_steps=EPISODE_FRAMES, end_prob=0.01, layout='random'):
        if tau_mode not in ('fixed', 'policy'):
            raise ValueError(f"tau_mode must be 'fixed' or 'policy', got {tau_mode!r}")
        if layout not in ('random', 'fixed'):
            raise ValueError(f"layout must be 'random' or 'fixed', got {layout!r}")
        self.layout = layout
        self.num_envs, self.tau_mode, self.max_steps = int(num_envs), tau_mode, int(max_steps)
        self.end_prob, self._tau = float(end_prob), float(tau)
        self.single_observation_space = spaces.Box(0, 255, (3, 96, 96), np.uint8)
        self.single_action_space = spaces.Box(-np.inf, np.inf, (4,), np.float32)
        self.observation_space = spaces.Box(0, 255, (self.num_envs, 3, 96, 96), np.uint8)
        self.action_space = spaces.Box(-np.inf, np.inf, (self.num_envs, 4), np.float32)
        n = self.num_envs
        self.dot, self.goal = np.zeros((n, 2)), np.zeros((n, 2))
        self.t, self.ret = np.zeros(n, int), np.zeros(n)
        self.tau, self.tau_step = np.zeros(n), np.zeros(n, bool)
        self.rngs = [np.random.default_rng([seed, i]) for i in range(n)]

    def set_tau(self, value):
        """tau of the episodes that start from now on (tau_mode='fixed')."""
        self._tau = float(value)

    def close(self):
        pass

    def _begin(self, i):
        self.t[i], self.ret[i] = 0, 0.0
        if self.tau_mode == 'policy':
            self.tau_step[i], self.tau[i] = True, 0.0
        else:
            self._place(i, self._tau)

    def _place(self, i, tau):
        self.tau[i], self.tau_step[i] = tau, False
        rng = self.rngs[i]
        if self.layout == 'fixed':
            self.dot[i] = (28.0, 48.0) + rng.uniform(-4, 4, 2)
            self.goal[i] = (68.0, 48.0)
            return
        self.dot[i] = 48 + rng.uniform(-8, 8, 2)
        self.goal[i] = 48 + tau * rng.uniform(-30, 30, 2)

    def _obs(self, i):
        img = np.zeros((3, 96, 96), np.uint8)
        if self.tau_step[i]:
            return img
        img[:] = 200
        gx, gy = np.clip(self.goal[i].astype(int), 2, 93)
        img[:, gy - 2:gy + 3, gx - 2:gx + 3] = 0
        dx, dy = np.clip(self.dot[i].astype(int), 1, 94)
        img[0, dy - 1:dy + 2, dx - 1:dx + 2] = 255
        img[1:, dy - 1:dy + 2, dx - 1:dx + 2] = 0
        return img

    def _state(self, i):
        s = np.zeros(STATE_DIM, np.float32)
        if self.tau_step[i]:
            return s                     # nothing is known before the scene is drawn
        s[0:2], s[2:4] = self.dot[i] / 96, self.goal[i] / 96
        s[4], s[5] = self.tau[i], self.t[i] / self.max_steps
        return s

    def _info(self):
        n = self.num_envs
        return {'state': np.stack([self._state(i) for i in range(n)]),
                'tau': self.tau.astype(np.float32).copy(), 'tau_step': self.tau_step.copy(),
                'remaining_prr': np.array([self._remaining(i) for i in range(n)], np.float32),
                'remaining_gt': np.array([self._remaining(i) for i in range(n)], np.float32)}

    def _remaining(self, i):
        return float(min(1.0, np.linalg.norm(self.dot[i] - self.goal[i]) / 48))

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.rngs = [np.random.default_rng([int(seed), i]) for i in range(self.num_envs)]
        for i in range(self.num_envs):
            self._begin(i)
        return np.stack([self._obs(i) for i in range(self.num_envs)]), self._info()

    def step(self, actions):
        actions = np.asarray(actions, np.float32).reshape(self.num_envs, 4)
        n = self.num_envs
        reward, terminated, truncated = np.zeros(n, np.float32), np.zeros(n, bool), np.zeros(n, bool)
        for i in range(n):
            self.t[i] += 1
            if self.tau_step[i]:
                self._place(i, 1.0 / (1.0 + np.exp(-float(actions[i, 3]))))
                continue
            self.dot[i] += 2.0 * np.clip(actions[i, :2], -4, 4)
            if not ((0 <= self.dot[i]) & (self.dot[i] < 96)).all():
                reward[i], terminated[i] = -1.0, True
            else:
                reward[i] = np.exp(-np.linalg.norm(self.dot[i] - self.goal[i]) / 10.0)
                terminated[i] = self.rngs[i].random() < self.end_prob
            truncated[i] = not terminated[i] and self.t[i] >= self.max_steps
        self.ret += reward
        done = terminated | truncated
        info_final = self._info() if done.any() else None
        final_obs = np.zeros((n, 3, 96, 96), np.uint8)
        episode = {k: np.zeros(n, np.float32) for k in ('r', 'l', 'remaining_prr', 'remaining_gt', 'tau')}
        for i in np.flatnonzero(done):
            final_obs[i] = self._obs(i)
            episode['r'][i], episode['l'][i] = self.ret[i], self.t[i]
            episode['remaining_prr'][i] = episode['remaining_gt'][i] = self._remaining(i)
            episode['tau'][i] = self.tau[i]
            self._begin(i)
        obs = np.stack([self._obs(i) for i in range(n)])
        info = self._info()
        if done.any():
            info['final_obs'], info['_final_obs'] = final_obs, done.copy()
            info['final_state'], info['_final_state'] = info_final['state'], done.copy()
            episode['_episode'] = done.copy()
            info['episode'], info['_episode'] = episode, done.copy()
        return obs, reward, terminated, truncated, info
