"""What a toy-env policy has learned: where its mean action points, and what it does (issue 14).

For a `train --env toy` checkpoint, on 256 fresh scenes at tau = 1:
  - the cosine between the actor's mean (dx, dy) at an episode's first frame and the direction
    from the dot to the square, and the mean's length (sigma is the noise beside it);
  - for a Q critic, the same cosine for dQ/da at the mean (does Q know which way is better?);
  - how well a linear read-out of the encoder's features predicts that direction (R^2 on
    held-out scenes): can the features carry what the actor needs?
  - on one rollout of the training's own size (GAE as in training): the correlation between the
    normalized advantage and the action noise along, and across, the direction to the square
    (the signal PPO has to follow), and the mean action's component along that direction;
  - 100 steps with mean actions and with sampled ones on 128 scenes: the remaining distance
    (of the start's 48 px) after 1, 10, 30 and 100 frames, the share of episodes still inside
    the picture, and the return.

    python results/toy_policy_probe.py /work/runs/toy_kp_cte_sig037/checkpoint.pt
"""
import argparse

import numpy as np
import torch

from rlp_policy_pkg import checkpoint, ppo
from rlp_policy_pkg.networks import POSITION_MASK, Agent
from rlp_policy_pkg.rollout import RolloutCollector
from rlp_policy_pkg.toy_env import ToyVectorEnv


def load(path):
    ckpt = checkpoint.load(path, kind='train')          # validated, config as a Config
    cfg = ckpt['config']
    agent = Agent(cfg)
    agent.load_state_dict(ckpt['model'])
    return agent.set_precision(cfg.precision).eval(), cfg


def first_frames(n, seed):
    env = ToyVectorEnv(n, tau=1.0, seed=seed, end_prob=0.0)
    obs, info = env.reset(seed=seed)
    direction = torch.as_tensor(env.goal - env.dot, dtype=torch.float32)
    return torch.as_tensor(obs)[None], torch.as_tensor(info['state'])[None], direction


def cosine(a, b):
    return float(torch.nn.functional.cosine_similarity(a, b, dim=-1).mean())


def direction_probe(agent, cfg):
    obs, priv, direction = first_frames(256, seed=123)
    starts = torch.ones(1, 256, dtype=torch.bool)
    state = agent.initial_state(256)
    with torch.no_grad():
        features, mu, _ = agent.actor(obs, starts, state[0])
    mean = mu[0, :, :2]
    print(f'mean action: cosine to the square {cosine(mean, direction):.3f}, length '
          f'{float(mean.norm(dim=-1).mean()):.3f}, sigma {float(agent.log_std[:2].detach().exp().mean()):.3f}')
    if cfg.critic == 'q':
        action = mu[0].clone().requires_grad_(True)
        q, _ = agent.critic(features, priv, action[None], starts, state[1])
        grad, = torch.autograd.grad(q.sum(), action)
        print(f'dQ/da at the mean: cosine to the square {cosine(grad[:, :2], direction):.3f}')
    obs, _, direction = first_frames(1024, seed=7)
    with torch.no_grad():
        features, _, _ = agent.actor(obs, torch.ones(1, 1024, dtype=torch.bool), agent.initial_state(1024)[0])
    x = torch.cat([features[0].float(), torch.ones(1024, 1)], 1)
    w = torch.linalg.lstsq(x[:768], direction[:768], driver='gelsd').solution
    err = ((x[768:] @ w - direction[768:]) ** 2).sum()
    total = ((direction[768:] - direction[768:].mean(0)) ** 2).sum()
    print(f'linear read-out of the features -> direction: R^2 {float(1 - err / total):.3f} (held-out)')


def advantage_probe(agent, cfg, seed=11):
    torch.manual_seed(seed)                              # the rollout's action noise
    env = ToyVectorEnv(cfg.envs_per_worker, tau=1.0, seed=seed)
    collector = RolloutCollector(env, agent, cfg)
    collector.restart(seed)
    buf, _ = collector.collect(cfg.steps_per_env())
    values, boot = ppo.baseline(cfg, buf)
    adv = ppo.gae(buf['rewards'], values, boot, buf['dones'], cfg.gamma, cfg.gae_lambda)
    adv = (adv - adv.mean()) / adv.std()
    to_goal = (buf['priv'][..., 2:4] - buf['priv'][..., 0:2]) * 96       # state: dot, goal / 96
    far = to_goal.norm(dim=-1) > 3                                       # px
    unit = to_goal / to_goal.norm(dim=-1, keepdim=True).clamp_min(1e-6)
    first = (buf['state0'][0][0], buf['state0'][1][0])     # the actor's (h, c) at the rollout's start
    with torch.no_grad():
        _, mu, _ = agent.actor(buf['obs'], buf['starts'], first)
    noise = buf['actions'][..., :2] - mu[..., :2]
    along = (noise * unit).sum(-1)
    across = noise[..., 0] * unit[..., 1] - noise[..., 1] * unit[..., 0]
    corr = [float(torch.corrcoef(torch.stack([adv[far], x[far]]))[0, 1]) for x in (along, across)]
    print(f'advantage vs action noise: correlation {corr[0]:.3f} along the way to the square, '
          f'{corr[1]:.3f} across it; mean action along it {float((mu[..., :2] * unit).sum(-1)[far].mean()):.3f}')


def rollout_probe(agent, deterministic, n=128, seed=5):
    torch.manual_seed(0)
    env = ToyVectorEnv(n, tau=1.0, seed=seed, end_prob=0.0, max_steps=10 ** 6)
    obs, info = env.reset(seed=seed)
    state, starts = agent.initial_state(n), torch.ones(n, dtype=torch.bool)
    mask = torch.tensor(POSITION_MASK).expand(n, 4)
    alive, ret, marks = np.ones(n, bool), np.zeros(n), []
    for t in range(1, 101):
        action, _, _, _, state, _ = agent.step(torch.as_tensor(obs), torch.as_tensor(info['state']),
                                               starts, state, mask, deterministic=deterministic)
        starts = torch.zeros(n, dtype=torch.bool)
        obs, reward, terminated, _, info = env.step(action.numpy())
        ret += reward * alive
        alive &= ~terminated
        if t in (1, 10, 30, 100) and alive.any():
            remaining = np.linalg.norm(env.dot - env.goal, axis=1)[alive] / 48
            marks.append(f'{t}: {remaining.mean():.2f}')
    kind = 'mean actions' if deterministic else 'sampled    '
    print(f'{kind}  remaining after frame {", ".join(marks)}; inside {alive.mean():.2f}; '
          f'return {ret.mean():.1f}')


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('checkpoint')
    args = p.parse_args()
    torch.set_num_threads(1)
    agent, cfg = load(args.checkpoint)
    direction_probe(agent, cfg)
    advantage_probe(agent, cfg)
    for deterministic in (True, False):
        rollout_probe(agent, deterministic)


if __name__ == '__main__':
    main()
