"""End-to-end PPO training frames/s with the paper's network on this machine.

One worker, the SPR vector env (fast renderer), the paper recipe (CNN-LSTM, M = 4096,
5 epochs, minibatch 256); the time of each iteration is split into env stepping, rollout
inference and the PPO update. Goal (issue 6): at least 400 frames/s on 2 CPU cores; the
paper reports about 80 frames/s on 8 processes and two GPUs.
"""
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

from rlp_policy_pkg.config import recipe  # noqa: E402
from rlp_policy_pkg.train import Trainer  # noqa: E402


def measure(threads, rollout_frames, envs, iterations, device):
    torch.set_num_threads(threads)
    cfg = recipe('paper', rollout_frames=rollout_frames, envs_per_worker=envs, curriculum='sdc')
    trainer = Trainer(cfg, device=device)
    trainer.train_iteration()                          # warm-up: allocations, oneDNN kernels
    env = infer = update = wall = 0.0
    for _ in range(iterations):
        t0 = time.perf_counter()
        m = trainer.train_iteration()
        wall += time.perf_counter() - t0
        env += m['env_time']
        infer += m['inference_time']
        update += m['update_time']
    frames = iterations * cfg.rollout_frames
    trainer.env.close()
    return {'threads': threads, 'envs': envs, 'rollout_frames': rollout_frames,
            'frames_per_s': frames / wall,
            'env_ms_per_frame': 1e3 * env / frames, 'inference_ms_per_frame': 1e3 * infer / frames,
            'update_ms_per_frame': 1e3 * update / frames,
            'other_ms_per_frame': 1e3 * (wall - env - infer - update) / frames,
            'hidden': cfg.hidden, 'network': cfg.network, 'epochs': cfg.epochs}


def main():
    p = parser(__doc__.split('\n')[0])
    p.add_argument('--device', default='cpu')
    args = p.parse_args()
    cores = len(os.sched_getaffinity(0))
    if args.quick:
        runs = [measure(cores, 512, 8, 1, args.device)]
    else:
        runs = [measure(t, 4096, 8, 2, args.device) for t in sorted({1, cores})]
    best = max(runs, key=lambda r: r['frames_per_s'])
    for r in runs:
        print(f"threads {r['threads']}: {r['frames_per_s']:.0f} frames/s = env {r['env_ms_per_frame']:.2f} + "
              f"inference {r['inference_ms_per_frame']:.2f} + update {r['update_ms_per_frame']:.2f} + "
              f"other {r['other_ms_per_frame']:.2f} ms/frame")
    report('train_throughput', {'runs': runs, 'best': best, 'goal_frames_per_s': 400,
                                'paper_frames_per_s': 80, 'cores': cores, 'device': args.device,
                                'quick': args.quick},
           f"{best['frames_per_s']:.0f}", 'frames/s',
           f"{best['frames_per_s'] / 400:.2f}x the 400 frames/s goal; {cores} cores, "
           f"{best['threads']} threads, {args.device}; env {best['env_ms_per_frame']:.2f}, inference "
           f"{best['inference_ms_per_frame']:.2f}, update {best['update_ms_per_frame']:.2f} ms/frame")


if __name__ == '__main__':
    main()
