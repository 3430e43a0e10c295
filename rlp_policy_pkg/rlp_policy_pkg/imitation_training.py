"""The actor's regression on the servo's actions (imitation.py's recipe), the held-out check
and the checkpoints an imitation run ships."""
import time

import numpy as np
import torch

from rlp_sim_pkg.patterns import LEARNED

from . import checkpoint as ckpt_io
from .actions import ACTION_CLIP
from .config import recipe
from .episodes import episode_seed, run_episodes
from .networks import OBS_SHAPE
from .policies import ActorPolicy


def imitation_loss(mu, target, tau_step, tau_weight=0.1):
    """Mean squared error in units of the action box: positions on frames, tau on tau steps."""
    frame = (~tau_step).to(mu.dtype)
    err = ((mu - target) / ACTION_CLIP) ** 2
    pos = (err[..., :3].sum(-1) * frame).sum() / frame.sum().clamp(min=1.0) / 3.0
    ts = tau_step.to(mu.dtype)
    tau = (err[..., 3] * ts).sum() / ts.sum().clamp(min=1.0)
    return pos + tau_weight * tau, pos.detach(), tau.detach()


def train_block(agent, opt, block, seq_len, max_grad_norm=1.0, device='cpu', env_slice=None):
    """One pass over a block's chunks in time order (truncated BPTT). -> list of losses."""
    cols = slice(None) if env_slice is None else env_slice
    obs = block.obs[:, cols]
    n = obs.shape[1]
    state = agent.actor_core.initial_state(n, device)
    losses = []
    for t0 in range(0, obs.shape[0], seq_len):
        t1 = min(t0 + seq_len, obs.shape[0])
        starts = block.starts[t0:t1, cols].to(device)
        if t0 == 0:
            starts = starts.clone()
            starts[0] = True
        _, mu, state = agent.actor(obs[t0:t1].to(device), starts, state)
        loss, pos, _ = imitation_loss(mu, block.target[t0:t1, cols].to(device),
                                      block.tau_step[t0:t1, cols].to(device))
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if max_grad_norm:
            torch.nn.utils.clip_grad_norm_(agent.actor_parameters(), max_grad_norm)
        opt.step()
        state = tuple(s.detach() for s in state)
        losses.append(loss.item())
    return losses


def train_updates(agent, opt, dataset, updates, seq_len, rng, streams=32, device='cpu',
                  deadline=None, max_grad_norm=1.0, progress_every=10.0):
    """About `updates` optimizer steps over random blocks / env groups of the data set;
    a progress line every `progress_every` seconds (0: none)."""
    losses, done, frames = [], 0, 0
    last = time.time()
    while done < updates and dataset.blocks:
        if progress_every and time.time() - last > progress_every:
            last = time.time()
            print(f'  updates {done}/{updates} loss {np.mean(losses[-50:]):.4f}', flush=True)
        block = dataset.blocks[int(rng.integers(len(dataset.blocks)))]
        n = block.obs.shape[1]
        lo = int(rng.integers(0, max(1, n - streams + 1)))
        got = train_block(agent, opt, block, seq_len, max_grad_norm, device=device,
                          env_slice=slice(lo, lo + streams))
        losses += got
        done += len(got)
        frames += block.obs.shape[0] * min(streams, n - lo)
        if deadline is not None and time.time() > deadline:
            break
    return losses, done, frames


def sdc_config(hidden=128, seed=0, encoder='conv', laser_crop=0, keypoints=None):
    """The config a shipped imitation actor is built from (curriculum sdc: tau step first)."""
    extra = {} if keypoints is None else {'keypoints': keypoints}
    cfg = recipe('paper', curriculum='sdc', hidden=hidden, seed=seed, encoder=encoder,
                 laser_crop=laser_crop, **extra)
    cfg.validate()
    return cfg


def policy_payload(agent, cfg, counters):
    """A 'policy' checkpoint (checkpoint.py) of the agent's actor: what load_policy reads."""
    actor = {k: v.detach().cpu().clone() for k, v in agent.state_dict().items()
             if k.startswith(ckpt_io.ACTOR_PREFIXES)}
    return {'format': ckpt_io.FORMAT, 'version': ckpt_io.VERSION, 'kind': 'policy',
            'config': cfg.to_dict(), 'model': actor, 'counters': dict(counters)}


def heldout_eval(agent, episodes=2, taus=(0.0, 1.0), patterns=LEARNED, base_seed=1, device='cpu'):
    """Deterministic episodes on held-out scene seeds (base_seed 1; the evaluation CLI uses 0).

    -> {tau: (mean remaining_gt, mean remaining_prr, mean reward)}, chosen tau (sigmoid of
    the tau-step mean on a blank observation).
    """
    policy = ActorPolicy(ckpt_io.Policy(agent, device), 'imitation', True, uses_tau_step=True)
    jobs = [(p, e, episode_seed(p, e, base_seed)) for p in patterns for e in range(episodes)]
    out = {}
    for tau in taus:
        eps = run_episodes(policy, jobs, tau, num_envs=len(jobs))
        out[tau] = (float(np.mean([e.remaining_gt for e in eps])),
                    float(np.mean([e.remaining_prr for e in eps])),
                    float(np.mean([e.reward for e in eps])))
    agent.train()
    with torch.no_grad():
        blank = torch.zeros(1, 1, *OBS_SHAPE, dtype=torch.uint8, device=device)
        _, mu, _ = agent.actor(blank, torch.ones(1, 1, dtype=torch.bool, device=device),
                               agent.actor_core.initial_state(1, device))
    return out, float(torch.sigmoid(mu[0, 0, 3]))
