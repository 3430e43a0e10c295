"""Collecting one worker's share of a PPO rollout from a vector env.

The env contract (rlp_policy_pkg.vector_env.SPRVectorEnv): same-step autoreset, so the
observation returned with done=True is already the next episode's first frame (the finished
one's is info['final_obs']); info['state'] is the critic's 25-d privileged state and
info['tau_step'] marks SDC tau-step observations.

A rollout is time-major: every tensor is (T, E, ...) for T steps of E envs. It records what the
update needs to recompute the same numbers (obs, privileged state, actions, episode starts,
log-prob masks, each step's previous exploration noise (networks.Agent.exploration) and the
recurrent state at the start of every seq_len chunk) and what GAE needs
(rewards, Q, and `boot_q`: the Q of the step after each one, 0 after a terminal step and
Q(final obs) after a time-limit end; `v` and `boot_v` the same for the advantage's baseline V,
see Agent.step).
"""
import time

import numpy as np
import torch

from rlp_description.image_msgs import IMAGE_SIZE

from .networks import NEXT_PIXEL_DIM, POSITION_MASK, TAU_MASK


def _per_env_final(info, key, n):
    """info[key] as a list of n entries (None where absent), whatever the vector env packs."""
    value = info.get(key)
    if value is None:
        return [None] * n
    mask = info.get('_' + key)
    out = []
    for i in range(n):
        if mask is not None and not mask[i]:
            out.append(None)
        else:
            out.append(value[i])
    return out


def aux_targets(info, n):
    """(n, 4) float32: laser and next pattern pixel (x, y) scaled to [-1, 1], NaN where unknown."""
    parts = [np.asarray(info.get(key, np.full((n, 2), np.nan)), np.float64).reshape(n, 2)
             for key in ('laser_pixel', 'next_pixel')]
    return (np.concatenate(parts, 1) / (IMAGE_SIZE / 2) - 1.0).astype(np.float32)


class RolloutCollector:
    """Keeps the env's current observation and the recurrent state between rollouts."""

    def __init__(self, env, agent, cfg, device='cpu'):
        self.env, self.agent, self.cfg, self.device = env, agent, cfg, torch.device(device)
        self.n = env.num_envs
        self.position_mask = torch.tensor(POSITION_MASK, device=self.device)
        self.tau_mask = torch.tensor(TAU_MASK, device=self.device)
        self.obs = self.info = self.starts = self.rstate = self.aux = self.noise = None
        self.env_time = self.infer_time = 0.0

    def restart(self, seed):
        """New episodes everywhere (env.reset(seed)), recurrent state zeroed."""
        obs, info = self.env.reset(seed=int(seed))
        self._set_current(obs, info)
        self.starts = torch.ones(self.n, dtype=torch.bool, device=self.device)
        self.rstate = self.agent.initial_state(self.n, self.device)
        self.noise = torch.zeros((self.n, 4), device=self.device)

    def _set_current(self, obs, info):
        self.obs = torch.as_tensor(np.asarray(obs), device=self.device)
        self.info = info
        self.priv = self._privileged(info['state'], info)
        tau_step = torch.as_tensor(np.asarray(info.get('tau_step', np.zeros(self.n, bool))),
                                   device=self.device)
        self.mask = torch.where(tau_step[:, None], self.tau_mask, self.position_mask)
        if self.cfg.aux_coef > 0:
            self.aux = torch.as_tensor(aux_targets(info, self.n), device=self.device)

    def _privileged(self, state, info=None):
        """The critic's privileged state (n, D): the env's, and with cfg.critic_next_pixel the
        laser and next pattern pixel (0 where unknown, and for a finished episode's last frame,
        whose pixels the env does not report)."""
        priv = torch.as_tensor(np.asarray(state, np.float32), device=self.device)
        if not self.cfg.critic_next_pixel:
            return priv
        n = priv.shape[0]
        if info is None:
            pixels = np.zeros((n, NEXT_PIXEL_DIM), np.float32)
        else:
            pixels = np.nan_to_num(aux_targets(info, n))
        return torch.cat([priv, torch.as_tensor(pixels, device=self.device)], 1)

    def collect(self, steps, should_stop=None, check_every=16):
        """`steps` env steps -> (rollout dict, episode stats dict), or None if `should_stop()`."""
        cfg, agent, dev, n, L = self.cfg, self.agent, self.device, self.n, self.cfg.seq_len
        buf = {
            'obs': torch.zeros((steps, n) + tuple(self.obs.shape[1:]), dtype=torch.uint8, device=dev),
            'priv': torch.zeros((steps, n, self.priv.shape[1]), device=dev),
            'actions': torch.zeros((steps, n, 4), device=dev),
            'masks': torch.zeros((steps, n, 4), device=dev),
            'prev_noise': torch.zeros((steps, n, 4), device=dev),
            'starts': torch.zeros((steps, n), dtype=torch.bool, device=dev),
            'logp': torch.zeros((steps, n), device=dev),
            'q': torch.zeros((steps, n), device=dev),
            'rewards': torch.zeros((steps, n), device=dev),
            'dones': torch.zeros((steps, n), dtype=torch.bool, device=dev),
            'boot_q': torch.zeros((steps, n), device=dev),
            'v': torch.zeros((steps, n), device=dev),
            'boot_v': torch.zeros((steps, n), device=dev),
        }
        if cfg.aux_coef > 0:              # the auxiliary loss's targets (networks.Agent.aux_head)
            buf['aux'] = torch.zeros((steps, n, 4), device=dev)
        chunk_state = [[] for _ in range(4)]    # actor h, c, critic h, c at each chunk start
        stats = {'r': [], 'l': [], 'remaining_prr': [], 'remaining_gt': [], 'tau': [],
                 'tau_chosen': [], 'tau_frames': []}
        for t in range(steps):
            if should_stop is not None and t % check_every == 0 and should_stop():
                return None
            if t % L == 0:
                for k, s in enumerate((*self.rstate[0], *self.rstate[1])):
                    chunk_state[k].append(s.clone())
            t0 = time.perf_counter()
            action, logp, q, v, self.rstate, noise = agent.step(
                self.obs, self.priv, self.starts, self.rstate, self.mask, prev_noise=self.noise)
            if t > 0:
                self._bootstrap(buf, t - 1, q, v)
            for name, value in (('obs', self.obs), ('priv', self.priv), ('actions', action),
                                ('masks', self.mask), ('prev_noise', self.noise),
                                ('starts', self.starts), ('logp', logp), ('q', q), ('v', v)):
                buf[name][t] = value
            # only position steps carry their noise on (a tau step's position part is ignored)
            self.noise = noise * self.mask * self.position_mask
            if cfg.aux_coef > 0:
                buf['aux'][t] = self.aux
            tau_steps = self.mask[:, 3] > 0
            if tau_steps.any():
                stats['tau_chosen'] += torch.sigmoid(action[tau_steps, 3]).tolist()
            if 'tau' in self.info:                   # the level each frame is played at
                stats['tau_frames'] += np.asarray(self.info['tau'])[~tau_steps.cpu().numpy()].tolist()
            action_np = action.cpu().numpy().astype(np.float32)
            t1 = time.perf_counter()
            obs, reward, terminated, truncated, info = self.env.step(action_np)
            t2 = time.perf_counter()
            terminated, truncated = np.asarray(terminated, bool), np.asarray(truncated, bool)
            done = terminated | truncated
            buf['rewards'][t] = torch.as_tensor(np.asarray(reward, np.float32), device=dev)
            buf['dones'][t] = torch.as_tensor(done, device=dev)
            if cfg.bootstrap_truncated and (truncated & ~terminated).any():
                buf['boot_q'][t], buf['boot_v'][t] = self._final_q(truncated & ~terminated, info)
            self._record_episodes(info, stats)
            self._set_current(obs, info)
            self.starts = torch.as_tensor(done, device=dev)
            self.noise = torch.where(self.starts[:, None], 0.0, self.noise)
            self.infer_time += t1 - t0 + time.perf_counter() - t2
            self.env_time += t2 - t1
        # Bootstrap the last step from the next frame (its action sampled, state not advanced).
        t0 = time.perf_counter()
        _, _, q, v, _, _ = agent.step(self.obs, self.priv, self.starts, self.rstate, self.mask,
                                      prev_noise=self.noise)
        self._bootstrap(buf, steps - 1, q, v)
        self.infer_time += time.perf_counter() - t0
        buf['state0'] = tuple(torch.stack(s) for s in chunk_state)   # (C, layers, E, H)
        return buf, stats

    @staticmethod
    def _bootstrap(buf, t, q, v):
        """Step t's boot_q / boot_v become the next step's Q / V where step t did not end."""
        done = buf['dones'][t]
        buf['boot_q'][t] = torch.where(done, buf['boot_q'][t], q)
        buf['boot_v'][t] = torch.where(done, buf['boot_v'][t], v)

    def _final_q(self, which, info):
        """Q(final obs, a ~ pi) and V(final obs) for envs in `which` (zeros elsewhere),
        continuing their pre-reset recurrent state and exploration noise."""
        idx = np.flatnonzero(which)
        obs_list = _per_env_final(info, 'final_obs', self.n)
        state_list = _per_env_final(info, 'final_state', self.n)
        out_q = torch.zeros(self.n, device=self.device)
        out_v = torch.zeros(self.n, device=self.device)
        ok = [i for i in idx if obs_list[i] is not None and state_list[i] is not None]
        if not ok:
            return out_q, out_v
        obs = torch.as_tensor(np.stack([obs_list[i] for i in ok]), device=self.device)
        priv = self._privileged(np.stack([state_list[i] for i in ok]))
        sel = torch.as_tensor(ok, device=self.device)
        (ah, ac), (ch, cc) = self.rstate
        state = ((ah[:, sel], ac[:, sel]), (ch[:, sel], cc[:, sel]))
        starts = torch.zeros(len(ok), dtype=torch.bool, device=self.device)
        mask = self.position_mask.expand(len(ok), 4)
        _, _, q, v, _, _ = self.agent.step(obs, priv, starts, state, mask,
                                           prev_noise=self.noise[sel])
        out_q[sel], out_v[sel] = q, v
        return out_q, out_v

    @staticmethod
    def _record_episodes(info, stats):
        ep = info.get('episode')
        if not ep:
            return
        mask = info.get('_episode', ep.get('_episode') if isinstance(ep, dict) else None)
        if mask is None:
            return
        for i in np.flatnonzero(np.asarray(mask)):
            for key in ('r', 'l', 'remaining_prr', 'remaining_gt', 'tau'):
                if key in ep:
                    stats[key].append(float(np.asarray(ep[key])[i]))


def to_sequences(buf, seq_len):
    """(T, E, ...) rollout -> (seq_len, S, ...) training sequences, S = T / seq_len * E.

    Sequence j = chunk c of env e with j = c * E + e; its initial state is state0[c][:, e].
    """
    out = {}
    for key, v in buf.items():
        if key == 'state0':
            # (C, layers, E, H) -> (layers, C * E, H)
            out[key] = tuple(s.permute(1, 0, 2, 3).reshape(s.shape[1], -1, s.shape[3]) for s in v)
            continue
        t, e = v.shape[:2]
        c = t // seq_len
        v = v.reshape(c, seq_len, e, *v.shape[2:]).transpose(0, 1)     # (L, C, E, ...)
        out[key] = v.reshape(seq_len, c * e, *v.shape[3:])
    return out
