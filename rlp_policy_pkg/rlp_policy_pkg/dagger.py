"""DAgger's data (imitation.py's recipe): servo-labelled blocks of env streams, the aggregate
data set, and the rounds that collect, train and check the actor."""
import math
import time

import numpy as np
import torch

from rlp_sim_pkg.patterns import LEARNED

from . import checkpoint as ckpt_io
from .actions import ACTION_CLIP
from .imitation_training import heldout_eval, train_updates

LOG_COLUMNS = ('round', 'frames', 'dataset_frames', 'updates', 'sample_frames', 'wall_time',
               'beta', 'train_loss', 'collect_remaining_gt', 'episode_reward', 'remaining',
               'remaining_gt_tau0', 'remaining_gt_tau1', 'remaining_prr_tau0',
               'remaining_prr_tau1', 'tau')
BIG_LOGIT = 30.0          # sigmoid(+-30) is 0 / 1 to float precision


def logit(p):
    p = float(np.clip(p, 1e-6, 1 - 1e-6))
    return math.log(p / (1 - p))


def draw_tau_logits(rng, n, p0=0.25, p1=0.25):
    """Tau-step actions whose sigmoid is the episode's level: 0, 1 or uniform in between."""
    u = rng.random(n)
    tau = rng.random(n)
    out = np.log(np.clip(tau, 1e-6, 1 - 1e-6) / np.clip(1 - tau, 1e-6, 1))
    out[u < p0] = -BIG_LOGIT
    out[(u >= p0) & (u < p0 + p1)] = BIG_LOGIT
    return out


class Block:
    """T frames of N env streams in time order: obs (T, N, 3, 96, 96) uint8, starts and
    tau_step (T, N) bool, target (T, N, 4) float32 (the servo's action; tau logit target on
    tau steps)."""

    def __init__(self, obs, starts, tau_step, target, beta):
        self.obs = torch.from_numpy(obs)
        self.starts = torch.from_numpy(starts)
        self.tau_step = torch.from_numpy(tau_step)
        self.target = torch.from_numpy(target)
        self.beta = float(beta)

    @property
    def frames(self):
        return int(self.starts.numel())


class Dataset:
    """The aggregate of all blocks (DAgger's D); at most `max_frames`, oldest dropped first."""

    def __init__(self, max_frames=None):
        self.blocks, self.max_frames = [], max_frames

    def add(self, block):
        self.blocks.append(block)
        while self.max_frames and self.frames > self.max_frames and len(self.blocks) > 1:
            self.blocks.pop(0)

    @property
    def frames(self):
        return sum(b.frames for b in self.blocks)


def collect(env, servo, steps, rng, policy=None, beta=1.0, tau_target=0.9, p0=0.25, p1=0.25,
            reset_options=None):
    """Run env for `steps` steps; behaviour beta * servo + (1 - beta) * policy; label = servo.

    `env` is an SPRVectorEnv in tau_mode 'policy'; it is reset here (fresh episodes, its
    stream of scenes continues). Returns (Block, stats) with stats['remaining_gt'] the final
    ground-truth remaining ratios of the episodes that ended.
    """
    n = env.num_envs
    obs, info = env.reset(options=reset_options)
    servo.reset(n)
    if policy is not None:
        policy.reset(n)
    o = np.zeros((steps, n, *obs.shape[1:]), np.uint8)
    starts = np.zeros((steps, n), bool)
    tau_step = np.zeros((steps, n), bool)
    target = np.zeros((steps, n, 4), np.float32)
    ended = []
    tau_label = logit(tau_target)
    for t in range(steps):
        o[t], starts[t], tau_step[t] = obs, info['episode_start'], info['tau_step']
        label = servo.act(obs, info).astype(np.float32)
        act = label.copy()
        if policy is not None and beta < 1.0:
            mu = policy.act(obs, starts=info['episode_start'])
            # the servo's probing frames and the tau step are the servo's / collector's own
            own = servo.probing() | info['tau_step']
            mix = beta * label[:, :3] + (1.0 - beta) * mu[:, :3]
            act[:, :3] = np.where(own[:, None], label[:, :3], mix)
            act[:, :3] = np.clip(act[:, :3], -ACTION_CLIP, ACTION_CLIP)
            servo.executed(act, ~own)
        ts = info['tau_step']
        act[ts, 3] = draw_tau_logits(rng, int(ts.sum()), p0, p1)
        label[ts] = 0.0
        label[ts, 3] = tau_label
        target[t] = label
        obs, _, _, _, info = env.step(act)
        if info['_episode'].any():
            ended += list(info['episode']['remaining_gt'][info['_episode']])
    return Block(o, starts, tau_step, target, beta), {'remaining_gt': ended}


def rounds(agent, opt, env, servo, data, args, counters, rng, device, started, deadline):
    """DAgger's rounds counters['round'] + 1 .. args.rounds (imitate's flags in `args`), until
    the deadline: collect into `data`, train the actor, check it on held-out scenes.

    Round 0 collects servo blocks only; round r >= 1 runs beta_r * servo + (1 - beta_r) *
    policy with beta_r = beta0 / 2^(r - 1). Updates `counters` in place (wall_time counted
    from `started`); yields each round's log row (LOG_COLUMNS) and its seconds spent
    collecting, training and checking.
    """
    wall0 = counters['wall_time']
    reset_opts = None
    if args.fixed_patterns:
        reset_opts = {'patterns': [LEARNED[i % len(LEARNED)] for i in range(env.num_envs)]}
    # a resumed run rebuilds its data set: servo blocks, and (for DAgger rounds) policy blocks
    first_round = counters['round'] + 1
    for r in range(first_round, args.rounds + 1):
        if time.time() > deadline:
            break
        beta = 1.0 if r == 0 else args.beta0 * 0.5 ** (r - 1)
        nblocks = args.blocks0 if r == 0 or not data.blocks else args.blocks
        policy = None if beta >= 1.0 else ckpt_io.Policy(agent, device)
        ended = []
        t0 = time.time()
        for _ in range(nblocks):
            blk, st = collect(env, servo, args.steps, rng, policy, beta, args.tau_target,
                              args.p0, args.p1, reset_opts)
            data.add(blk)
            ended += st['remaining_gt']
            counters['frames'] += blk.frames
        if r == first_round and r > 0:          # resumed: add servo data as in round 0
            for _ in range(args.blocks0 - 1):
                blk, _ = collect(env, servo, args.steps, rng, None, 1.0, args.tau_target,
                                 args.p0, args.p1, reset_opts)
                data.add(blk)
                counters['frames'] += blk.frames          # collected again: frames all the same
        agent.train()
        t1 = time.time()
        for g in opt.param_groups:
            g['lr'] = args.lr if r < 3 else args.lr * 0.5
        losses, done, seen = train_updates(agent, opt, data, args.updates0 if r == 0 else args.updates,
                                           args.seq_len, rng, args.streams, device=device,
                                           deadline=deadline, max_grad_norm=args.grad_clip)
        counters['updates'] += done
        counters['sample_frames'] += seen
        t2 = time.time()
        ev, chosen = heldout_eval(agent, args.eval_episodes, device=device)
        counters['round'] = r
        counters['wall_time'] = wall0 + time.time() - started
        mean_gt = 0.5 * (ev[0.0][0] + ev[1.0][0])
        row = {'round': r, 'frames': counters['frames'], 'dataset_frames': data.frames,
               'updates': counters['updates'], 'sample_frames': counters['sample_frames'],
               'wall_time': round(counters['wall_time'], 1), 'beta': beta,
               'train_loss': float(np.mean(losses[-50:])) if losses else float('nan'),
               'collect_remaining_gt': float(np.mean(ended)) if ended else float('nan'),
               'episode_reward': 0.5 * (ev[0.0][2] + ev[1.0][2]), 'remaining': mean_gt,
               'remaining_gt_tau0': ev[0.0][0], 'remaining_gt_tau1': ev[1.0][0],
               'remaining_prr_tau0': ev[0.0][1], 'remaining_prr_tau1': ev[1.0][1],
               'tau': chosen}
        yield row, {'collect': t1 - t0, 'train': t2 - t1, 'eval': time.time() - t2}
