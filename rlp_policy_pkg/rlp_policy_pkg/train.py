"""Train the SPR policy: PPO (eqs. 7-10) with a curriculum, on one or N workers (eqs. 12-13).

    ros2 run rlp_policy_pkg train --curriculum sdc --frames 20000 --out runs/sdc
    python -m rlp_policy_pkg.train --curriculum sdc --workers 2 ...        # spawns 2 workers
    torchrun --nproc-per-node 2 -m rlp_policy_pkg.train --curriculum sdc ...
    ros2 run rlp_policy_pkg train --out runs/sdc --resume                 # continue exactly
    ros2 run rlp_policy_pkg train --init runs/imitation/best.pt ...       # PPO from an imitation actor

Each iteration: every worker collects rollout_frames / N frames from its vector env, computes
GAE, the root gathers and updates, workers soft-update towards the root. Writes, under --out:
progress.csv and tb/ (TensorBoard) with the same columns every run, checkpoint.pt every
--ckpt-every iterations (atomically), at the end and on SIGTERM / Ctrl-C, and policy.pt (the
actor alone) at the end.

Exact resume: episodes are restarted from seeds derived from (seed, rank, iteration) at every
iteration that is a multiple of ckpt_every, in every run. A run resumed from such a checkpoint
therefore repeats an uninterrupted run bit for bit (on the same machine and thread count).
A checkpoint written on a signal in mid-iteration holds the state at that iteration's start;
resuming it restarts the episodes there (everything else is exact).
"""
import argparse
import contextlib
import csv
import dataclasses
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import torch
from rlp_sim_pkg.patterns import parse_list

from . import checkpoint as ckpt_io
from . import ppo
from .config import CURRICULA, ENCODERS, NETWORKS, RECIPES, REWARDS, Config, recipe
from .curricula import Curriculum
from .distributed import Comm
from .networks import Agent
from .rollout import RolloutCollector

COLUMNS = ('iteration', 'frames', 'wall_time', 'fps', 'episodes', 'episode_reward',
           'episode_length', 'remaining', 'remaining_prr', 'remaining_gt', 'tau', 'tau_chosen',
           'episode_tau',
           'policy_loss', 'q_loss', 'entropy', 'approx_kl', 'clip_frac', 'explained_variance',
           'action_std', 'env_time', 'inference_time', 'update_time', 'comm_time', 'aux_loss')


def make_env(kind, cfg, num_envs, curriculum, patterns=None):
    tau = curriculum.tau(0) or 0.0
    kwargs = dict(tau=tau, tau_mode=curriculum.tau_mode, seed=cfg.seed, max_steps=cfg.max_steps)
    if patterns:
        kwargs['patterns'] = patterns
    if kind == 'toy':
        from .toy_env import ToyVectorEnv
        return ToyVectorEnv(num_envs, **kwargs)
    from .vector_env import SPRVectorEnv
    return SPRVectorEnv(num_envs, renderer='fast', reward=cfg.reward, **kwargs)


def _mean(values):
    return float(np.mean(values)) if len(values) else float('nan')


class Trainer:
    """One worker's share of training; the root (rank 0) also owns the optimizers."""

    def __init__(self, cfg: Config, comm: Comm = None, device='cpu', env=None, env_kind='spr',
                 patterns=None, stop=None, threads=None):
        self.cfg, self.comm, self.device = cfg, comm or Comm.single(), torch.device(device)
        # threads=None leaves torch's thread count alone. Given a count, rollouts run on one
        # thread (inference on a few frames gains nothing from more, only waits) and the update
        # on `threads`.
        self.update_threads = threads
        cfg.validate(self.comm.world)
        torch.manual_seed(cfg.seed)                  # same initial networks everywhere
        self.agent = Agent(cfg).to(self.device).set_precision(cfg.precision)
        self.comm.sync_parameters(self.agent)
        self.opt_actor, self.opt_critic = (ppo.make_optimizers(self.agent, cfg)
                                           if self.comm.is_root else (None, None))
        torch.manual_seed(int(np.random.SeedSequence([cfg.seed, self.comm.rank]).generate_state(1)[0]))
        self.curriculum = Curriculum(cfg.curriculum, cfg.total_frames)
        self.env = env if env is not None else make_env(env_kind, cfg, cfg.envs_per_worker,
                                                        self.curriculum, patterns)
        if self.env.num_envs != cfg.envs_per_worker:
            raise ValueError(f'the env has {self.env.num_envs} envs, the config {cfg.envs_per_worker}')
        self.collector = RolloutCollector(self.env, self.agent, cfg, self.device)
        self.iteration, self.frames, self.episodes, self.wall_time = 0, 0, 0, 0.0
        self.restart_pending = True
        self.stop = stop if stop is not None else threading.Event()   # set by SIGTERM / Ctrl-C
        self._start_rng = ckpt_io.rng_state()

    # --- one iteration ---
    def should_stop(self):
        """True on every worker as soon as any of them was asked to stop (a collective)."""
        return self.comm.any(self.stop.is_set())

    def train_iteration(self):
        """Collect, gather, update, soft-update. -> metrics dict (root), {} (others), None if stopped."""
        cfg, comm = self.cfg, self.comm
        t_start = time.perf_counter()
        self._start_rng = ckpt_io.rng_state()
        if self.restart_pending or self.iteration % cfg.ckpt_every == 0:
            seed = np.random.SeedSequence([cfg.seed, comm.rank, self.iteration]).generate_state(1)[0]
            self.collector.restart(seed)
            self.restart_pending = False
        tau = self.curriculum.tau(self.frames)
        if tau is not None:
            self.env.set_tau(tau)
        self.collector.env_time = self.collector.infer_time = 0.0

        with self._threads(1 if self.update_threads else None):
            out = self.collector.collect(cfg.steps_per_env(comm.world), self.should_stop)
        if out is None:
            self.restart_pending = True
            return None
        buf, stats = out
        t_rollout = time.perf_counter()
        seqs = ppo.prepare(cfg, buf)
        gathered = comm.gather_sequences(seqs)
        all_stats = comm.gather_object(stats)
        t_update = time.perf_counter()
        metrics = {}
        if comm.is_root:
            with self._threads(self.update_threads):
                metrics = ppo.update(self.agent, self.opt_actor, self.opt_critic,
                                     ppo.cat_sequences(gathered), cfg,
                                     train_actor=self.frames >= cfg.actor_frozen_frames)
        t_updated = time.perf_counter()
        comm.soft_update(self.agent, cfg.beta)
        t_end = time.perf_counter()

        self.iteration += 1
        self.frames += cfg.rollout_frames
        self.wall_time += t_end - t_start
        if not comm.is_root:
            return {}
        merged = {k: [v for s in all_stats for v in s[k]] for k in stats}
        self.episodes += len(merged['r'])
        gt, prr = _mean(merged['remaining_gt']), _mean(merged['remaining_prr'])
        # tau: the fixed curriculum's level, or under SDC the mean level the frames were played at
        played = _mean(merged['tau_frames'])
        metrics.update(
            iteration=self.iteration, frames=self.frames, wall_time=self.wall_time,
            fps=cfg.rollout_frames / (t_end - t_start), episodes=self.episodes,
            episode_reward=_mean(merged['r']), episode_length=_mean(merged['l']),
            remaining=gt if not math.isnan(gt) else prr, remaining_prr=prr, remaining_gt=gt,
            tau=tau if tau is not None else played, tau_chosen=_mean(merged['tau_chosen']),
            episode_tau=_mean(merged['tau']),
            action_std=float(self.agent.log_std.detach()[:3].exp().mean()),
            env_time=self.collector.env_time, inference_time=self.collector.infer_time,
            update_time=t_updated - t_update,
            comm_time=(t_update - t_rollout) + (t_end - t_updated))
        return metrics

    @contextlib.contextmanager
    def _threads(self, n):
        before = torch.get_num_threads()
        if n and self.device.type == 'cpu':
            torch.set_num_threads(n)
        try:
            yield
        finally:
            torch.set_num_threads(before)

    # --- checkpoints ---
    def state(self, at_iteration_start=False):
        """Everything to resume; gathered from all workers. -> payload on the root, None elsewhere."""
        rng = self._start_rng if at_iteration_start else ckpt_io.rng_state()
        params = (None if self.comm.is_root else
                  torch.nn.utils.parameters_to_vector(self.agent.parameters()).detach().cpu())
        workers = self.comm.gather_object({'rng': rng, 'params': params})
        if not self.comm.is_root:
            return None
        return {'format': ckpt_io.FORMAT, 'version': ckpt_io.VERSION, 'kind': 'train',
                'config': self.cfg.to_dict(),
                'model': {k: v.detach().cpu() for k, v in self.agent.state_dict().items()},
                'optim_actor': self.opt_actor.state_dict(),
                'optim_critic': self.opt_critic.state_dict(),
                'counters': {'iteration': self.iteration, 'frames': self.frames,
                             'episodes': self.episodes, 'wall_time': self.wall_time},
                'curriculum': self.curriculum.state_dict(),
                'world': self.comm.world, 'workers': workers}

    def save(self, path, at_iteration_start=False):
        payload = self.state(at_iteration_start)
        if payload is not None:
            ckpt_io.save(path, payload)

    def init_actor(self, ckpt, path='checkpoint', log_std=None):
        """The actor's weights from a checkpoint (every worker reads the same file); the
        critic and the optimizers keep their fresh start. `log_std` replaces the checkpoint's
        log sigma (an imitation actor never trained it: sigma 1 would bury its actions in noise)."""
        ckpt_io.check_state_dict(path, ckpt['model'], self.agent.state_dict(),
                                 only=ckpt_io.ACTOR_PREFIXES)
        actor = {k: v for k, v in ckpt['model'].items() if k.startswith(ckpt_io.ACTOR_PREFIXES)}
        self.agent.load_state_dict(actor, strict=False)
        if log_std is not None:
            with torch.no_grad():
                self.agent.log_std.fill_(float(log_std))

    def load(self, ckpt, path='checkpoint'):
        """Restores a payload from checkpoint.load(); every worker reads the same file."""
        for name in ('value_mean', 'value_std'):     # runs saved before value normalization
            ckpt['model'].setdefault(name, self.agent.state_dict()[name])
        ckpt_io.check_state_dict(path, ckpt['model'], self.agent.state_dict())
        if ckpt.get('world', 1) != self.comm.world:
            raise ckpt_io.CheckpointError(
                f"checkpoint {path} was written by {ckpt.get('world')} workers, "
                f'this run has {self.comm.world}; resume with --workers {ckpt.get("world")}')
        self.agent.load_state_dict(ckpt['model'])
        if self.comm.is_root:
            try:
                self.opt_actor.load_state_dict(ckpt['optim_actor'])
                self.opt_critic.load_state_dict(ckpt['optim_critic'])
            except (ValueError, KeyError, RuntimeError) as exc:
                raise ckpt_io.CheckpointError(f'checkpoint {path}: optimizer state does not fit: {exc}') from None
        try:
            self.curriculum.load_state_dict(ckpt['curriculum'])
        except ValueError as exc:
            raise ckpt_io.CheckpointError(f'checkpoint {path}: {exc}') from None
        c = ckpt['counters']
        self.iteration, self.frames = int(c['iteration']), int(c['frames'])
        self.episodes, self.wall_time = int(c['episodes']), float(c['wall_time'])
        mine = ckpt['workers'][self.comm.rank]
        if mine['params'] is not None:
            torch.nn.utils.vector_to_parameters(mine['params'].to(self.device), list(self.agent.parameters()))
        ckpt_io.set_rng_state(mine['rng'])
        self.restart_pending = True


# ----------------------------------------------------------------------------------------
# Logging

class RunLog:
    """progress.csv (+ TensorBoard under tb/) with COLUMNS, one row per iteration."""

    def __init__(self, out, resume_iteration=None, tensorboard=True):
        self.path = os.path.join(out, 'progress.csv')
        rows = []
        if resume_iteration is not None and os.path.exists(self.path):
            with open(self.path, newline='') as f:
                rows = [r for r in csv.DictReader(f) if int(r['iteration']) <= resume_iteration]
        self.file = open(self.path, 'w', newline='')
        self.writer = csv.DictWriter(self.file, COLUMNS, extrasaction='ignore')
        self.writer.writeheader()
        self.writer.writerows(rows)
        self.file.flush()
        self.tb = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter
            frames = int(rows[-1]['frames']) if rows else 0
            self.tb = SummaryWriter(os.path.join(out, 'tb'), purge_step=frames + 1 if rows else None)

    def write(self, metrics):
        self.writer.writerow({k: metrics.get(k, float('nan')) for k in COLUMNS})
        self.file.flush()
        if self.tb is not None:
            for k in COLUMNS[2:]:
                v = metrics.get(k)
                if v is not None and not (isinstance(v, float) and math.isnan(v)):
                    self.tb.add_scalar(f'train/{k}', v, metrics['frames'])
            self.tb.flush()

    def close(self):
        self.file.close()
        if self.tb is not None:
            self.tb.close()


def summary_line(m):
    return (f"it {m['iteration']} frames {m['frames']} fps {m['fps']:.0f} "
            f"reward {m['episode_reward']:.2f} remaining {m['remaining']:.3f} tau {m['tau']:.2f} "
            f"kl {m['approx_kl']:.4f} q_loss {m['q_loss']:.3g}")


# ----------------------------------------------------------------------------------------
# Command line

# Config fields settable from the command line (dest -> Config field).
OVERRIDES = {'curriculum': 'curriculum', 'frames': 'total_frames', 'envs_per_worker': 'envs_per_worker',
             'seed': 'seed', 'network': 'network', 'encoder': 'encoder', 'hidden': 'hidden',
             'rollout_frames': 'rollout_frames', 'minibatch_frames': 'minibatch_frames',
             'seq_len': 'seq_len', 'epochs': 'epochs', 'ckpt_every': 'ckpt_every',
             'max_steps': 'max_steps', 'precision': 'precision', 'value_norm': 'value_norm',
             'critic': 'critic', 'baseline': 'baseline', 'reward': 'reward', 'aux_coef': 'aux_coef', 'q_target': 'q_target', 'actor_lr': 'actor_lr', 'critic_lr': 'critic_lr',
             'actor_frozen_frames': 'actor_frozen_frames', 'init_log_std': 'init_log_std', 'c2': 'c2'}
# ...of which a resumed run may change these (the rest must match the checkpoint).
RESUME_MAY_CHANGE = ('total_frames', 'ckpt_every', 'precision')
# What shapes the actor: --init takes these from its checkpoint.
ACTOR_FIELDS = ('network', 'encoder', 'keypoints', 'hidden')


def build_parser():
    p = argparse.ArgumentParser(prog='train', description=__doc__.split('\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--recipe', default='paper', choices=sorted(RECIPES),
                   help='base configuration (paper: section IV-A of the paper)')
    p.add_argument('--curriculum', choices=CURRICULA, type=str.lower, help='default sdc')
    p.add_argument('--frames', type=int, help='total training frames T (default 1e7)')
    p.add_argument('--workers', type=int, help='worker processes N (under torchrun: WORLD_SIZE)')
    p.add_argument('--envs-per-worker', type=int, help='environments per worker (default 8)')
    p.add_argument('--seed', type=int, help='default 0')
    p.add_argument('--network', choices=NETWORKS, help='lstm (paper), fc, lstm2, lstm3')
    p.add_argument('--encoder', choices=ENCODERS, help='conv (paper) or keypoints (ours)')
    p.add_argument('--hidden', type=int, help='actor / critic core width (default 64)')
    p.add_argument('--rollout-frames', type=int, help='M, all workers together (default 4096)')
    p.add_argument('--minibatch-frames', type=int, help='default 256')
    p.add_argument('--seq-len', type=int, help='training sequence length (default 32)')
    p.add_argument('--epochs', type=int, help='PPO epochs (default 5)')
    p.add_argument('--ckpt-every', type=int, help='iterations between checkpoints (default 10)')
    p.add_argument('--max-steps', type=int, help='frames an episode (default 256)')
    p.add_argument('--value-norm', action=argparse.BooleanOptionalAction,
                   help='critic targets in running-statistics units (PopArt; default off)')
    p.add_argument('--reward', choices=REWARDS,
                   help='the SPR reward\'s terms: pr_cb_ms (paper, default), pr_cb or pr (Fig. 16 ablation)')
    p.add_argument('--aux-coef', type=float,
                   help='weight of the auxiliary loss on where the laser and the next pattern pixel are (ours; default 0)')
    p.add_argument('--critic', choices=('q', 'v'), help="q: Q(o, s, a) as in the paper (default); v: V(o, s)")
    p.add_argument('--baseline', choices=('mean_action', 'taken_action'),
                   help="the advantage's baseline: Q at the mean action (default) or Q of the taken one")
    p.add_argument('--q-target', choices=('td0', 'lambda'), help='td0: eq. 9 (default); lambda: GAE return')
    p.add_argument('--actor-lr', type=float, help='default 5e-5 (paper)')
    p.add_argument('--c2', type=float, help='weight of the entropy bonus (default 0.01, paper)')
    p.add_argument('--init-log-std', type=float,
                   help="log sigma of the actions at the start (default 0; with --init it replaces the checkpoint's)")
    p.add_argument('--actor-frozen-frames', type=int,
                   help='frames during which only the critic learns (default 0; for --init)')
    p.add_argument('--critic-lr', type=float, help='default 1e-3 (paper)')
    p.add_argument('--precision', choices=('auto', 'bf16', 'fp32'),
                   help='bf16: encoder and input projections in bfloat16 (default auto: where fast)')
    p.add_argument('--patterns', help='comma-separated names, groups, superformula specs or PNG paths '
                                      '(default: the learned set)')
    p.add_argument('--out', default=None, help='output directory (default runs/<curriculum>_s<seed>)')
    p.add_argument('--resume', nargs='?', const='auto', default=None, metavar='CHECKPOINT',
                   help='continue from CHECKPOINT (default: OUT/checkpoint.pt)')
    p.add_argument('--init', metavar='CHECKPOINT',
                   help="start the actor from this checkpoint's actor (e.g. an imitation "
                        'policy.pt); its network, encoder and width are used, the critic starts fresh')
    p.add_argument('--device', default='auto', choices=('auto', 'cpu', 'cuda'))
    p.add_argument('--threads', type=int, default=0, help='torch threads of the root\'s update (default: one per worker; rollouts always use 1)')
    p.add_argument('--env', default='spr', choices=('spr', 'toy'),
                   help='spr: the SPR environment; toy: a tiny stand-in for smoke tests')
    p.add_argument('--no-tensorboard', action='store_true')
    p.add_argument('--quiet', action='store_true', help='no progress bar or per-iteration lines')
    return p


def fail(msg):
    print(f'train: error: {msg}', file=sys.stderr)
    return 2


def config_from_args(args):
    overrides = {field: getattr(args, dest) for dest, field in OVERRIDES.items()
                 if getattr(args, dest) is not None}
    return recipe(args.recipe, **overrides), overrides


def resolve_device(name, local_rank):
    if name == 'auto':
        name = 'cuda' if torch.cuda.is_available() else 'cpu'
    if name == 'cuda':
        if not torch.cuda.is_available():
            raise ValueError('--device cuda: no CUDA device is available')
        torch.cuda.set_device(local_rank % torch.cuda.device_count())
        return torch.device('cuda', local_rank % torch.cuda.device_count())
    return torch.device('cpu')


def launch_workers(argv, workers):
    """`--workers N` without torchrun: N local copies of this command, gloo over loopback."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    procs = []
    for rank in range(workers):
        env = dict(os.environ, RANK=str(rank), LOCAL_RANK=str(rank), WORLD_SIZE=str(workers),
                   LOCAL_WORLD_SIZE=str(workers), MASTER_ADDR='127.0.0.1', MASTER_PORT=str(port))
        env.setdefault('GLOO_SOCKET_IFNAME', 'lo')
        procs.append(subprocess.Popen([sys.executable, '-m', 'rlp_policy_pkg.train', *argv], env=env))

    def forward(signum, frame):
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signum)
    signal.signal(signal.SIGTERM, forward)
    signal.signal(signal.SIGINT, forward)
    # A worker that fails leaves the others waiting in a collective: stop them too.
    while any(proc.poll() is None for proc in procs):
        if any(proc.poll() not in (None, 0) for proc in procs):
            forward(signal.SIGKILL, None)
        time.sleep(0.2)
    return max((proc.returncode for proc in procs), key=abs)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    under_torchrun = 'RANK' in os.environ and 'WORLD_SIZE' in os.environ
    if not under_torchrun and (args.workers or 1) > 1:
        return launch_workers(argv, args.workers)
    world = int(os.environ.get('WORLD_SIZE', 1))
    if args.workers and args.workers != world:
        return fail(f'--workers {args.workers} but WORLD_SIZE is {world}')
    local_rank = int(os.environ.get('LOCAL_RANK', 0))
    try:
        cfg, overrides = config_from_args(args)
        cfg.validate(world)
        if cfg.total_frames < cfg.rollout_frames:
            raise ValueError(f'--frames {cfg.total_frames} is less than one rollout '
                             f'({cfg.rollout_frames} frames): nothing would be trained')
        patterns = parse_list(args.patterns) if args.patterns else None
        device = resolve_device(args.device, local_rank)
    except ValueError as exc:
        return fail(str(exc))
    out = args.out or os.path.join('runs', f'{cfg.curriculum}_s{cfg.seed}')

    init = None
    if args.init:
        if args.resume is not None:
            return fail('give --init or --resume, not both (a resumed run has its own weights)')
        try:
            init = ckpt_io.load(args.init)
        except ckpt_io.CheckpointError as exc:
            return fail(str(exc))
        for field in ACTOR_FIELDS:
            theirs = getattr(init['config'], field)
            if field in overrides and overrides[field] != theirs:
                return fail(f'--init {args.init} has {field}={theirs!r}, this run asks for '
                            f'{overrides[field]!r}')
        cfg = dataclasses.replace(cfg, **{f: getattr(init['config'], f) for f in ACTOR_FIELDS})

    resume_path, ckpt = None, None
    if args.resume is not None:
        resume_path = os.path.join(out, 'checkpoint.pt') if args.resume == 'auto' else args.resume
        try:
            ckpt = ckpt_io.load(resume_path, kind='train')
        except ckpt_io.CheckpointError as exc:
            return fail(str(exc))
        saved = ckpt['config']
        for field, value in overrides.items():
            if field not in RESUME_MAY_CHANGE and getattr(saved, field) != value:
                return fail(f'checkpoint {resume_path} was trained with {field}={getattr(saved, field)!r}, '
                            f'this run asks for {value!r}')
        cfg = dataclasses.replace(saved, **{f: v for f, v in overrides.items() if f in RESUME_MAY_CHANGE})

    comm = Comm.from_env(device)
    # Rollouts run on one thread per worker. Only the root updates, while the other workers
    # wait for its parameters, so by default the update takes one thread per worker (2 workers
    # on 2 cores: 315 -> 416 frames/s). A lone worker keeps one thread: a second OpenMP thread
    # that must wait for a core busy with something else makes the update several times slower.
    threads = args.threads or min(comm.world, os.cpu_count() or 1)
    torch.set_num_threads(threads)
    stop = threading.Event()

    def on_signal(signum, frame):
        if stop.is_set() and signum == signal.SIGINT:
            raise KeyboardInterrupt
        stop.set()
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGTERM, signal.SIGINT)}

    log = None
    try:
        trainer = Trainer(cfg, comm, device, env_kind=args.env, patterns=patterns, stop=stop,
                          threads=threads)
        if ckpt is not None:
            trainer.load(ckpt, resume_path)
            ckpt = None
        if init is not None:
            trainer.init_actor(init, args.init, log_std=overrides.get('init_log_std'))
        if comm.is_root:
            os.makedirs(out, exist_ok=True)
            with open(os.path.join(out, 'config.json'), 'w') as f:
                json.dump({'config': cfg.to_dict(), 'argv': argv, 'world': world,
                           'device': str(device), 'recipe': args.recipe}, f, indent=2)
            log = RunLog(out, trainer.iteration if resume_path else None,
                         tensorboard=not args.no_tensorboard)
        code = run(trainer, cfg, out, log, args.quiet)
    except ckpt_io.CheckpointError as exc:
        return fail(str(exc))
    finally:
        if log is not None:
            log.close()
        comm.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code


def run(trainer, cfg, out, log, quiet):
    comm = trainer.comm
    path = os.path.join(out, 'checkpoint.pt')
    bar = None
    if comm.is_root and not quiet and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=cfg.total_frames, initial=min(trainer.frames, cfg.total_frames),
                   unit='frame', dynamic_ncols=True)
    try:
        while trainer.frames < cfg.total_frames:
            metrics = trainer.train_iteration()
            if metrics is None:                       # stopped in the rollout
                trainer.save(path, at_iteration_start=True)
                _say(comm, bar, quiet, f'stopped: checkpoint at iteration {trainer.iteration} in {path}')
                return 0
            if comm.is_root:
                log.write(metrics)
                if bar is not None:
                    bar.update(cfg.rollout_frames)
                    bar.set_postfix(fps=f"{metrics['fps']:.0f}", reward=f"{metrics['episode_reward']:.2f}",
                                    remaining=f"{metrics['remaining']:.3f}", tau=f"{metrics['tau']:.2f}")
                elif not quiet:
                    print(summary_line(metrics), flush=True)
            if trainer.iteration % cfg.ckpt_every == 0:
                trainer.save(path)
            if trainer.should_stop():
                trainer.save(path)
                _say(comm, bar, quiet, f'stopped: checkpoint at iteration {trainer.iteration} in {path}')
                return 0
        trainer.save(path)
        if comm.is_root:
            ckpt_io.export_policy(path, os.path.join(out, 'policy.pt'))
            _say(comm, bar, quiet, f'done: {trainer.frames} frames, checkpoint {path}, '
                                   f"policy {os.path.join(out, 'policy.pt')}")
        return 0
    finally:
        if bar is not None:
            bar.close()


def _say(comm, bar, quiet, msg):
    if comm.is_root:
        (bar.write if bar is not None else print)(msg)


if __name__ == '__main__':
    sys.exit(main())
