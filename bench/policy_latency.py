"""Per-frame inference latency of the paper's actor on CPU, batch 1 (what policy_node does).

Times Policy.act (checkpoint.load_actor's object): uint8 frame in, action out, LSTM state
kept, over a stream of frames. Goal (issue 6): p99 under 2 ms.
"""
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

from rlp_policy_pkg.checkpoint import Policy  # noqa: E402
from rlp_policy_pkg.config import recipe  # noqa: E402
from rlp_policy_pkg.networks import Agent  # noqa: E402


def measure(threads, frames):
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    policy = Policy(Agent(recipe('paper')))
    rng = np.random.default_rng(0)
    stream = rng.integers(0, 256, (16, 1, 3, 96, 96), dtype=np.uint8)
    policy.reset(1)
    for i in range(50):                                # warm-up
        policy.act(stream[i % 16])
    times = np.empty(frames)
    for i in range(frames):
        t0 = time.perf_counter()
        policy.act(stream[i % 16])
        times[i] = time.perf_counter() - t0
    ms = times * 1e3
    return {'threads': threads, 'frames': frames, 'p50_ms': float(np.percentile(ms, 50)),
            'p99_ms': float(np.percentile(ms, 99)), 'mean_ms': float(ms.mean()),
            'max_ms': float(ms.max())}


def main():
    args = parser(__doc__.split('\n')[0]).parse_args()
    cores = len(os.sched_getaffinity(0))
    frames = 1000 if args.quick else 5000
    runs = [measure(t, frames) for t in sorted({1, cores})]
    for r in runs:
        print(f"threads {r['threads']}: p50 {r['p50_ms']:.3f} ms, p99 {r['p99_ms']:.3f} ms, "
              f"max {r['max_ms']:.3f} ms over {r['frames']} frames")
    best = min(runs, key=lambda r: r['p99_ms'])
    cfg = recipe('paper')
    report('policy_latency', {'runs': runs, 'best': best, 'goal_p99_ms': 2.0, 'cores': cores,
                              'network': cfg.network, 'hidden': cfg.hidden},
           f"{best['p99_ms']:.3f}", 'ms p99',
           f"batch 1, CPU, {best['threads']} thread(s), {cfg.network} hidden {cfg.hidden}; "
           f"p50 {best['p50_ms']:.3f} ms; {2.0 / best['p99_ms']:.1f}x under the 2 ms goal")


if __name__ == '__main__':
    main()
