"""Textbook PPO on the toy env: is the dot-to-square task hard for any PPO from pixels? (issue 14)

A reference beside our learner, written the CleanRL way and sharing none of our PPO code: one
CNN (the paper's two convolutions, then a 256-unit layer) shared by a Gaussian policy over
(dx, dy) and a V head, pixels / 255 - 0.5, GAE (gamma 0.99, lambda 0.95), 4 epochs of 8
minibatches per 4,096-frame rollout, clip 0.2, value weight 0.5, no entropy bonus, Adam 2.5e-4,
gradients clipped at 0.5. The toy env at tau = 1 (the ERE curriculum of `train --env toy`).
One line per rollout: frames, the mean return of the last 100 episodes, sigma, and the
explained variance of V.

    python results/toy_reference_ppo.py --frames 163840
"""
import argparse
import time

import numpy as np
import torch
from torch import nn

from rlp_policy_pkg.toy_env import ToyVectorEnv

ENVS, STEPS, EPOCHS, MINIBATCHES = 32, 128, 4, 8
GAMMA, LAM, CLIP = 0.99, 0.95, 0.2


def layer(module, gain=np.sqrt(2)):
    nn.init.orthogonal_(module.weight, gain)
    nn.init.zeros_(module.bias)
    return module


class ActorCritic(nn.Module):
    def __init__(self, actions=2):
        super().__init__()
        self.encoder = nn.Sequential(
            layer(nn.Conv2d(3, 16, 8, 4, 2)), nn.ReLU(), layer(nn.Conv2d(16, 32, 4, 2, 1)), nn.ReLU(),
            nn.Flatten(), layer(nn.Linear(32 * 12 * 12, 256)), nn.ReLU())
        self.mu, self.v = layer(nn.Linear(256, actions), 0.01), layer(nn.Linear(256, 1), 1.0)
        self.log_std = nn.Parameter(torch.zeros(actions))

    def forward(self, obs):
        h = self.encoder(obs.float() / 255.0 - 0.5)
        return torch.distributions.Normal(self.mu(h), self.log_std.exp()), self.v(h).squeeze(-1)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--frames', type=int, default=163840)
    p.add_argument('--lr', type=float, default=2.5e-4)
    p.add_argument('--seed', type=int, default=0)
    args = p.parse_args()
    torch.manual_seed(args.seed)
    net = ActorCritic()
    opt = torch.optim.Adam(net.parameters(), lr=args.lr, eps=1e-5)
    env = ToyVectorEnv(ENVS, tau=1.0, seed=args.seed)
    obs = torch.as_tensor(env.reset(seed=args.seed)[0])
    returns, frames, start = [], 0, time.time()
    while frames < args.frames:
        rollout = {k: [] for k in ('obs', 'action', 'logp', 'v', 'reward', 'done')}
        for _ in range(STEPS):
            with torch.no_grad():
                dist, v = net(obs)
                action = dist.sample()
            padded = np.zeros((ENVS, 4), np.float32)
            padded[:, :2] = action.numpy()
            next_obs, reward, terminated, truncated, info = env.step(padded)
            for key, x in zip(rollout, (obs, action, dist.log_prob(action).sum(-1), v,
                                        torch.as_tensor(reward), torch.as_tensor(terminated | truncated))):
                rollout[key].append(x)
            if '_episode' in info:
                returns += list(info['episode']['r'][info['_episode']])
            obs, frames = torch.as_tensor(next_obs), frames + ENVS
        with torch.no_grad():
            last_v = net(obs)[1]
        b = {k: torch.stack(x) for k, x in rollout.items()}
        adv, running = torch.zeros_like(b['reward']), torch.zeros(ENVS)
        for t in reversed(range(STEPS)):
            next_v = last_v if t == STEPS - 1 else b['v'][t + 1]
            live = (~b['done'][t]).float()      # same-step autoreset: obs after a done is a new episode
            delta = b['reward'][t] + GAMMA * next_v * live - b['v'][t]
            running = delta + GAMMA * LAM * live * running
            adv[t] = running
        target = adv + b['v']
        flat = {k: x.flatten(0, 1) for k, x in b.items()}
        adv, target = adv.flatten(), target.flatten()
        for _ in range(EPOCHS):
            for idx in torch.randperm(ENVS * STEPS).chunk(MINIBATCHES):
                dist, v = net(flat['obs'][idx])
                ratio = (dist.log_prob(flat['action'][idx]).sum(-1) - flat['logp'][idx]).exp()
                a = (adv[idx] - adv[idx].mean()) / (adv[idx].std() + 1e-8)
                policy_loss = -torch.min(ratio * a, ratio.clamp(1 - CLIP, 1 + CLIP) * a).mean()
                loss = policy_loss + 0.5 * ((v - target[idx]) ** 2).mean()
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(net.parameters(), 0.5)
                opt.step()
        ev = 1 - (target - flat['v']).var() / target.var()
        print(f'frames {frames:7d}  return {np.mean(returns[-100:]):5.1f}  sigma {net.log_std.exp().mean():.3f}  '
              f'EV {ev:5.2f}  {time.time() - start:5.0f} s', flush=True)


if __name__ == '__main__':
    main()
