"""DAgger imitation of the servo baseline into the paper's actor (CNN + LSTM), for SDC.

    ros2 run rlp_policy_pkg imitate --out runs/imitation --minutes 40
    python -m rlp_policy_pkg.imitation --out runs/imitation --resume          # continue from OUT/imitation_state.pt

Why: PPO from scratch (the paper's recipe) needs ~1e7 frames; this machine trains ~300 frames/s.
The servo baseline (servo.py) traces well without training, from the same observation the
actor gets (I_reduce, no privileged state), so its actions are a teacher the actor can copy.

Recipe (each round writes a checkpoint, so a stop loses at most one round):
  round 0   servo trajectories from SPRVectorEnv in SDC mode (tau_mode='policy'): each episode
            starts with the blank tau step, whose tau action the collector draws (per episode:
            tau = 0 with prob. p0, tau = 1 with prob. p1, else uniform in [0, 1]), so the actor
            learns at every level, tau = 0 and tau = 1 included.
  training  regression of the actor's mean mu on the servo's position actions (dx, dy, dz),
            squared error in units of the +-4 action box, on whole env streams cut into
            truncated-BPTT chunks of `seq_len` frames in time order (the LSTM state is carried
            from chunk to chunk, detached, and zeroed where an episode starts); on tau steps only
            the tau logit is regressed, to logit(tau_target) (the SDC level the policy asks for).
  DAgger    round r >= 1: the behaviour is beta_r * servo + (1 - beta_r) * policy (positions;
            the servo's own probing frames are executed as the servo wants them, so its Jacobian
            is measured right, and its Broyden update sees the executed move), every visited
            state is labelled with the servo's action, added to the data set, and the actor is
            trained further on the aggregate.

Writes under --out: imitation.csv (frames collected, round, losses, held-out evaluation; with
the columns frames, episode_reward, remaining, tau that evaluate --training-log plots),
policy.pt (the latest actor, 'policy' checkpoint of checkpoint.py, config curriculum 'sdc' so
evaluation and policy_node feed it the tau step first), policy_round<r>.pt, best.pt (lowest
held-out remaining ratio so far) and imitation_state.pt (for --resume: network, optimizer,
round, counters; the data set is collected again).
"""
import argparse
import csv
import json
import math
import os
import sys
import time

import numpy as np
import torch

from rlp_sim_pkg.patterns import LEARNED

from . import checkpoint as ckpt_io
from .actions import ACTION_CLIP
from .config import ENCODERS, recipe
from .networks import Agent, layer_init
from .servo import Servo
from .train import resolve_device
from .vector_env import SPRVectorEnv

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


# ---- data ------------------------------------------------------------------------------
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


# ---- training --------------------------------------------------------------------------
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


# ---- evaluation and checkpoints --------------------------------------------------------
def sdc_config(hidden=128, seed=0, encoder='conv'):
    """The config a shipped imitation actor is built from (curriculum sdc: tau step first)."""
    return recipe('paper', curriculum='sdc', hidden=hidden, seed=seed, encoder=encoder)


def policy_payload(agent, cfg, counters):
    actor = {k: v.detach().cpu().clone() for k, v in agent.state_dict().items()
             if k.startswith(ckpt_io.ACTOR_PREFIXES)}
    return {'format': ckpt_io.FORMAT, 'version': ckpt_io.VERSION, 'kind': 'policy',
            'config': cfg.to_dict(), 'model': actor, 'counters': dict(counters)}


def heldout_eval(agent, episodes=2, taus=(0.0, 1.0), patterns=LEARNED, base_seed=1, device='cpu'):
    """Deterministic episodes on held-out scene seeds (base_seed 1; the evaluation CLI uses 0).

    -> {tau: (mean remaining_gt, mean remaining_prr, mean reward)}, chosen tau (sigmoid of
    the tau-step mean on a blank observation).
    """
    from .evaluate import episode_seed, run_episodes
    from .policies import ActorPolicy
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
        blank = torch.zeros(1, 1, 3, 96, 96, dtype=torch.uint8, device=device)
        _, mu, _ = agent.actor(blank, torch.ones(1, 1, dtype=torch.bool, device=device),
                               agent.actor_core.initial_state(1, device))
    return out, float(torch.sigmoid(mu[0, 0, 3]))


# ---- CLI -------------------------------------------------------------------------------
def build_parser():
    p = argparse.ArgumentParser(prog='imitate', description=__doc__.split('\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--out', default='runs/imitation')
    p.add_argument('--minutes', type=float, default=40.0, help='wall-time budget (default 40)')
    p.add_argument('--rounds', type=int, default=6, help='DAgger rounds after round 0 (default 6)')
    p.add_argument('--num-envs', type=int, default=32, help='envs collecting in parallel')
    p.add_argument('--steps', type=int, default=512, help='steps per env per collected block')
    p.add_argument('--blocks0', type=int, default=4, help='servo blocks of round 0 (default 4)')
    p.add_argument('--blocks', type=int, default=1, help='blocks per DAgger round (default 1)')
    p.add_argument('--updates0', type=int, default=600, help='updates after round 0')
    p.add_argument('--updates', type=int, default=300, help='updates per DAgger round')
    p.add_argument('--beta0', type=float, default=0.5, help='beta of round 1; halves each round')
    p.add_argument('--seq-len', type=int, default=16)
    p.add_argument('--streams', type=int, default=32, help='env streams per minibatch')
    p.add_argument('--lr', type=float, default=7e-4)
    p.add_argument('--hidden', type=int, default=128)
    p.add_argument('--encoder', choices=ENCODERS, default='conv',
                   help="actor encoder: conv (the paper's) or keypoints (spatial softmax)")
    p.add_argument('--tau-target', type=float, default=0.9, help='SDC level the policy asks for')
    p.add_argument('--p0', type=float, default=0.25, help='share of collected episodes at tau = 0')
    p.add_argument('--p1', type=float, default=0.25, help='share at tau = 1 (the rest: uniform)')
    p.add_argument('--fixed-patterns', action='store_true',
                   help='every block: env i starts with learned pattern i (num-envs = 15)')
    p.add_argument('--head-gain', type=float, default=0.0,
                   help='re-initialize the mean head with this orthogonal gain (0: keep 0.01)')
    p.add_argument('--grad-clip', type=float, default=1.0, help='gradient norm clip, 0: none')
    p.add_argument('--max-dataset-frames', type=int, default=130_000)
    p.add_argument('--eval-episodes', type=int, default=2, help='held-out episodes per pattern')
    p.add_argument('--renderer', default='fast', choices=('fast', 'pybullet'),
                   help="collection renderer: fast (default), or pybullet, sim_node's camera "
                        '(~40x slower; the held-out check stays on fast)')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--device', default='auto', choices=('auto', 'cpu', 'cuda'),
                   help='auto: CUDA where available, else CPU')
    p.add_argument('--resume', action='store_true', help='continue from OUT/imitation_state.pt')
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    t_start = time.time()
    deadline = t_start + 60.0 * args.minutes
    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    torch.manual_seed(args.seed)
    try:
        device = resolve_device(args.device, 0)
    except ValueError as exc:
        print(f'imitate: error: {exc}', file=sys.stderr)
        return 2
    cfg = sdc_config(args.hidden, args.seed, args.encoder)
    agent = Agent(cfg)
    if args.head_gain:              # PPO's 0.01 head gain starves the CNN of gradient in BC
        layer_init(agent.mu_head, args.head_gain)
    agent.to(device)
    print(f'imitate: {cfg.encoder} encoder, hidden {cfg.hidden}, on {device}', flush=True)
    opt = torch.optim.Adam(agent.actor_parameters(), lr=args.lr)
    counters = {'round': -1, 'frames': 0, 'updates': 0, 'sample_frames': 0, 'wall_time': 0.0}
    best = math.inf
    state_path = os.path.join(args.out, 'imitation_state.pt')
    if args.resume and os.path.isfile(state_path):
        st = torch.load(state_path, map_location='cpu', weights_only=True)
        agent.load_state_dict(st['model'])
        opt.load_state_dict(st['optim'])
        counters = dict(st['counters'])
        best = float(st.get('best', math.inf))
        rng = np.random.default_rng([args.seed, counters['round'] + 1])
        print(f"resumed after round {counters['round']}", flush=True)
    wall0 = counters['wall_time']
    with open(os.path.join(args.out, 'args.json'), 'w') as f:
        json.dump({'argv': sys.argv, 'args': vars(args), 'config': cfg.to_dict()}, f, indent=2)

    log_path = os.path.join(args.out, 'imitation.csv')
    new_log = not os.path.isfile(log_path)
    log_file = open(log_path, 'a', newline='')
    log = csv.DictWriter(log_file, LOG_COLUMNS)
    if new_log:
        log.writeheader()

    env = SPRVectorEnv(args.num_envs, patterns=LEARNED, tau_mode='policy',
                       seed=args.seed * 1000 + counters['round'] + 1, renderer=args.renderer)
    servo = Servo()
    data = Dataset(args.max_dataset_frames)
    reset_opts = None
    if args.fixed_patterns:
        reset_opts = {'patterns': [LEARNED[i % len(LEARNED)] for i in range(args.num_envs)]}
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
        counters['wall_time'] = wall0 + time.time() - t_start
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
        log.writerow(row)
        log_file.flush()
        payload = policy_payload(agent, cfg, counters)
        ckpt_io.save(os.path.join(args.out, f'policy_round{r}.pt'), payload)
        ckpt_io.save(os.path.join(args.out, 'policy.pt'), payload)
        if mean_gt < best:
            best = mean_gt
            ckpt_io.save(os.path.join(args.out, 'best.pt'), payload)
        ckpt_io.save(state_path, {'model': agent.state_dict(), 'optim': opt.state_dict(),
                                  'counters': counters, 'best': best})
        print(f"round {r}: beta {beta:.3f} frames {counters['frames']} data {data.frames} "
              f"updates {counters['updates']} loss {row['train_loss']:.4f} "
              f"collect {t1 - t0:.0f}s train {t2 - t1:.0f}s eval {time.time() - t2:.0f}s | "
              f"held-out remaining_gt tau0 {ev[0.0][0]:.4f} tau1 {ev[1.0][0]:.4f} "
              f"(servo collect {row['collect_remaining_gt']:.4f}) tau {chosen:.2f} "
              f"wall {counters['wall_time']:.0f}s", flush=True)
    log_file.close()
    env.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
