"""One worker's share of PPO training (the Trainer) and the loop that runs it to the end.

Each iteration: every worker collects rollout_frames / N frames from its vector env, computes
GAE, the root gathers and updates, workers soft-update towards the root (eqs. 12-13). The
loop writes checkpoint.pt every ckpt_every iterations (atomically), at the end and when asked
to stop, and policy.pt (the actor alone) at the end.

Exact resume: episodes are restarted from seeds derived from (seed, rank, iteration) at every
iteration that is a multiple of ckpt_every, in every run. A run resumed from such a checkpoint
therefore repeats an uninterrupted run bit for bit (on the same machine and thread count).
A checkpoint written on a signal in mid-iteration holds the state at that iteration's start;
resuming it restarts the episodes there (everything else is exact).
"""
import contextlib
import math
import os
import sys
import threading
import time

import numpy as np
import torch

from . import checkpoint as ckpt_io
from . import ppo
from .config import Config
from .curricula import Curriculum
from .distributed import Comm, parameters_to_vector, vector_to_parameters
from .networks import Agent
from .rollout import RolloutCollector
from .run_log import summary_line


def make_env(kind, cfg, num_envs, curriculum, patterns=None):
    """A worker's vector env: 'spr' (SPRVectorEnv, fast renderer) or 'toy' (toy_env.py)."""
    tau = curriculum.tau(0) or 0.0
    kwargs = dict(tau=tau, tau_mode=curriculum.tau_mode, seed=cfg.seed, max_steps=cfg.max_steps)
    if patterns:
        kwargs['patterns'] = patterns
    if kind == 'toy':
        from .toy_env import ToyVectorEnv
        return ToyVectorEnv(num_envs, **kwargs)
    from .vector_env import SPRVectorEnv
    return SPRVectorEnv(num_envs, renderer='fast', reward=cfg.reward, sdc_gain=cfg.sdc_gain,
                        next_pixel=cfg.aux_coef > 0 or cfg.critic_next_pixel, **kwargs)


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
        restarted = self.restart_pending or self.iteration % cfg.ckpt_every == 0
        if restarted:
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
            comm_time=(t_update - t_rollout) + (t_end - t_updated),
            # the episodes of an iteration that began with a restart are only those shorter
            # than its frames per env: its remaining ratio is biased toward early failures
            restarted=int(restarted))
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
                  parameters_to_vector(self.agent.parameters()).cpu())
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
            self.set_log_std(log_std)

    def set_log_std(self, log_std):
        """Sets the actor's log sigma on every action dimension (the optimizer's moments stay)."""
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
            ppo.set_learning_rates(self.opt_actor, self.opt_critic, self.cfg)
        try:
            self.curriculum.load_state_dict(ckpt['curriculum'])
        except ValueError as exc:
            raise ckpt_io.CheckpointError(f'checkpoint {path}: {exc}') from None
        c = ckpt['counters']
        self.iteration, self.frames = int(c['iteration']), int(c['frames'])
        self.episodes, self.wall_time = int(c['episodes']), float(c['wall_time'])
        mine = ckpt['workers'][self.comm.rank]
        if mine['params'] is not None:
            vector_to_parameters(mine['params'].to(self.device), list(self.agent.parameters()))
        ckpt_io.set_rng_state(mine['rng'])
        self.restart_pending = True



def run(trainer, out, log, quiet=False, keep_every=0):
    """Train until cfg.total_frames or a stop; checkpoints to OUT/checkpoint.pt, policy.pt at
    the end, metrics into `log` (a run_log.RunLog, root only). With keep_every > 0 the actor of
    the first checkpoint past each multiple of keep_every frames is also kept, as
    OUT/snapshots/policy_<frames>.pt (learning curves measured afterwards). -> exit code 0."""
    comm, cfg = trainer.comm, trainer.cfg
    path = os.path.join(out, 'checkpoint.pt')

    def save():
        trainer.save(path)
        if comm.is_root and keep_every > 0:
            keep_snapshot(path, out, trainer.frames, keep_every)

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
                _say(comm, bar, f'stopped: checkpoint at iteration {trainer.iteration} in {path}')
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
                save()
            if trainer.should_stop():
                save()
                _say(comm, bar, f'stopped: checkpoint at iteration {trainer.iteration} in {path}')
                return 0
        save()
        if comm.is_root:
            ckpt_io.export_policy(path, os.path.join(out, 'policy.pt'))
            _say(comm, bar, f'done: {trainer.frames} frames, checkpoint {path}, '
                             f"policy {os.path.join(out, 'policy.pt')}")
        return 0
    finally:
        if bar is not None:
            bar.close()


def keep_snapshot(path, out, frames, every):
    """Exports the checkpoint's actor to OUT/snapshots/ unless one of this frame bucket is kept."""
    folder = os.path.join(out, 'snapshots')
    os.makedirs(folder, exist_ok=True)
    bucket = frames // every
    kept = [int(n[len('policy_'):-3]) // every for n in os.listdir(folder)
            if n.startswith('policy_') and n.endswith('.pt') and n[len('policy_'):-3].isdigit()]
    if bucket not in kept:
        ckpt_io.export_policy(path, os.path.join(folder, f'policy_{frames}.pt'))


def _say(comm, bar, msg):
    if comm.is_root:
        (bar.write if bar is not None else print)(msg)
