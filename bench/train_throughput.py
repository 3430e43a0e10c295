"""End-to-end PPO training frames/s with the paper's network on this machine.

The SPR vector env (fast renderer), the paper recipe (CNN-LSTM, M = 4096, 5 epochs,
minibatch 256, SDC), each iteration's time split into env stepping, rollout inference and the
PPO update. Two set-ups:
  1 worker      in this process, for each torch thread count asked for
  N workers     `train --workers N` (N = cores), one thread each, read back from progress.csv
each as the old path, fp32 with 8 envs a worker (the baseline of the same run), then bf16 (the
encoder and the cores' input projections under autocast) with 8 envs and with 32, today's
default (Config.envs_per_worker: inference on 32 frames at a time costs less a frame).
Goal (issue 14): at least 800 frames/s on 2 CPU cores (moonshot 1,000); the paper reports
about 80 frames/s on 8 processes and two GPUs.
"""
import csv
import os
import subprocess
import sys
import tempfile
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

from rlp_policy_pkg.config import recipe  # noqa: E402
from rlp_policy_pkg.trainer import Trainer  # noqa: E402


def split(frames, wall, env, infer, update):
    return {'frames_per_s': frames / wall, 'env_ms_per_frame': 1e3 * env / frames,
            'inference_ms_per_frame': 1e3 * infer / frames, 'update_ms_per_frame': 1e3 * update / frames,
            'other_ms_per_frame': 1e3 * (wall - env - infer - update) / frames}


def one_worker(threads, rollout_frames, iterations, precision, envs, hidden=None):
    torch.set_num_threads(threads)
    extra = {'hidden': hidden} if hidden else {}
    cfg = recipe('paper', rollout_frames=rollout_frames, curriculum='sdc', precision=precision,
                 envs_per_worker=envs, **extra)
    trainer = Trainer(cfg, threads=threads)            # as the CLI: rollouts on 1 thread
    trainer.train_iteration()                          # warm-up: allocations, oneDNN kernels
    env = infer = update = wall = 0.0
    for _ in range(iterations):
        t0 = time.perf_counter()
        m = trainer.train_iteration()
        wall += time.perf_counter() - t0
        env, infer, update = env + m['env_time'], infer + m['inference_time'], update + m['update_time']
    trainer.env.close()
    return {'setup': f'1 worker, {threads} thread(s), {precision}, {envs} envs', 'workers': 1,
            'threads': threads, 'precision': precision, 'envs_per_worker': envs, 'hidden': cfg.hidden,
            **split(iterations * rollout_frames, wall, env, infer, update)}


def n_workers(workers, rollout_frames, iterations, precision, envs, hidden=None):
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, '-m', 'rlp_policy_pkg.train', '--workers', str(workers),
               '--rollout-frames', str(rollout_frames), '--frames', str((iterations + 1) * rollout_frames),
               '--out', out, '--no-tensorboard', '--quiet', '--ckpt-every', '1000',
               '--precision', precision, '--envs-per-worker', str(envs)]
        if hidden:
            cmd += ['--hidden', str(hidden)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(out, 'progress.csv'), newline='') as f:
            rows = list(csv.DictReader(f))[1:]           # the first iteration is the warm-up
    total = lambda k: sum(float(r[k]) for r in rows)   # noqa: E731
    wall = sum(rollout_frames / float(r['fps']) for r in rows)
    # env and inference are the root's share; the other workers run theirs at the same time
    return {'setup': f'{workers} workers (1 rollout thread each, {workers}-thread update), {precision}, '
                     f'{envs} envs each',
            'workers': workers, 'threads': 1, 'precision': precision, 'envs_per_worker': envs,
            'hidden': hidden or recipe('paper').hidden,
            **split(len(rows) * rollout_frames, wall, total('env_time'), total('inference_time'),
                    total('update_time'))}


def machine_gflops():
    """fp32 matmul GFLOP/s on one thread: this VM's speed varies, this puts runs side by side."""
    torch.set_num_threads(1)
    a, b = torch.randn(1024, 1024), torch.randn(1024, 1024)
    a @ b
    best = float('inf')
    for _ in range(5):
        t0 = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t0)
    return 2 * 1024 ** 3 / best / 1e9


def main():
    p = parser(__doc__.split('\n')[0])
    p.add_argument('--threads', type=int, nargs='*', help='1-worker thread counts (default 1 and all cores)')
    p.add_argument('--hidden', type=int, help="override the recipe's core width")
    args = p.parse_args()
    cores = len(os.sched_getaffinity(0))
    gflops = machine_gflops()
    # quick: 1024 frames, 32 steps (one training sequence) for each of 32 envs
    frames, iterations = (1024, 1) if args.quick else (4096, 2)
    runs = []
    # the old path first: the baseline of this run
    for precision, envs in (('fp32', 8), ('bf16', 8), ('bf16', 32)):
        runs += [one_worker(t, frames, iterations, precision, envs, args.hidden)
                 for t in (args.threads or ([1] if args.quick else sorted({1, cores})))]
        if cores > 1 and not args.quick:
            runs.append(n_workers(cores, frames, iterations, precision, envs, args.hidden))
    for r in runs:
        print(f"{r['setup']}: {r['frames_per_s']:.0f} frames/s = env {r['env_ms_per_frame']:.2f} + "
              f"inference {r['inference_ms_per_frame']:.2f} + update {r['update_ms_per_frame']:.2f} + "
              f"other {r['other_ms_per_frame']:.2f} ms/frame")
    best = max(runs, key=lambda r: r['frames_per_s'])
    old = max((r for r in runs if r['precision'] == 'fp32'), key=lambda r: r['frames_per_s'])
    report('train_throughput', {'runs': runs, 'best': best, 'old_path_best': old,
                                'speedup_over_old_path': best['frames_per_s'] / old['frames_per_s'],
                                'goal_frames_per_s': 800, 'paper_frames_per_s': 80, 'cores': cores,
                                'quick': args.quick, 'rollout_frames': frames,
                                'load_average': os.getloadavg(), 'matmul_gflops_1thread': gflops},
           f"{best['frames_per_s']:.0f}", 'frames/s',
           f"{best['frames_per_s'] / old['frames_per_s']:.2f}x the old fp32 path's "
           f"{old['frames_per_s']:.0f} in the same run, {best['frames_per_s'] / 800:.2f}x the 800 frames/s goal; "
           f"{best['setup']} on {cores} cores ({gflops:.0f} GFLOP/s matmul); env {best['env_ms_per_frame']:.2f}, inference "
           f"{best['inference_ms_per_frame']:.2f}, update {best['update_ms_per_frame']:.2f} ms/frame")


if __name__ == '__main__':
    main()
