"""Per-frame inference latency of the actor on CPU, batch 1 (what policy_node does).

Times Policy.act (checkpoint.load_actor's object): uint8 frame in, action out, LSTM state
kept, over a stream of frames, for the paper's network (freshly initialized) and the shipped
model (policy_node's default). The frames are real I_reduce images of one SPR episode (the
shipped model's window on the dot looks for the dot in them; on random noise that search
would see thousands of candidates a frame, where a camera frame has a handful). Goal
(issue 6): p99 under 2 ms.
"""
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

from rlp_policy_pkg.checkpoint import Policy, load, load_actor  # noqa: E402
from rlp_policy_pkg.config import recipe  # noqa: E402
from rlp_policy_pkg.networks import Agent, _locate_laser_torch, locate_laser  # noqa: E402
from rlp_policy_pkg.policies import default_model_path  # noqa: E402


def paper_network():
    torch.manual_seed(0)
    return Policy(Agent(recipe('paper')))


def shipped_model():
    return load_actor(default_model_path())


NETWORKS = {'paper': paper_network, 'shipped': shipped_model}


def episode_frames(n=16):
    """n I_reduce frames (n, 1, 3, 96, 96) of an SPR episode whose dot moves across the board."""
    from rlp_policy_pkg.vector_env import SPRVectorEnv
    env = SPRVectorEnv(1, tau=1.0, seed=0)
    try:
        obs, _ = env.reset(seed=0)
        frames = [np.asarray(obs)]
        for _ in range(n - 1):
            obs, *_ = env.step(np.array([[1.0, -1.0, 0.0, 0.0]]))
            frames.append(np.asarray(obs))
    finally:
        env.close()
    return np.stack(frames)


def measure(network, threads, frames, stream):
    torch.set_num_threads(threads)
    policy = NETWORKS[network]()
    policy.reset(1)
    for i in range(50):                                # warm-up
        policy.act(stream[i % 16])
    times = np.empty(frames)
    for i in range(frames):
        t0 = time.perf_counter()
        policy.act(stream[i % 16])
        times[i] = time.perf_counter() - t0
    ms = times * 1e3
    return {'network': network, 'threads': threads, 'frames': frames,
            'p50_ms': float(np.percentile(ms, 50)), 'p99_ms': float(np.percentile(ms, 99)),
            'mean_ms': float(ms.mean()), 'max_ms': float(ms.max())}


def laser_search(stream, repeats):
    """The shipped model's dot search alone: its CPU (numpy) form against the torch form
    (CUDA's, and the CPU's before), at batch 1 (policy_node) and 512 (a training minibatch),
    interleaved so that both see the same machine. Median ms a call."""
    torch.set_num_threads(1)
    single = [torch.as_tensor(f) for f in stream]
    batch = torch.as_tensor(np.concatenate([stream[:, 0]] * 32))
    figures = {}
    cases = (('batch1', lambda fn, i: fn(single[i % 16])), ('batch512', lambda fn, i: fn(batch)))
    for label, calls in cases:
        n = repeats if label == 'batch1' else max(repeats // 200, 5)
        times = {'numpy': [], 'torch': []}
        for i in range(n):
            for name, fn in (('numpy', locate_laser), ('torch', _locate_laser_torch)):
                t0 = time.perf_counter()
                calls(fn, i)
                times[name].append(time.perf_counter() - t0)
        med = {k: float(np.median(v)) * 1e3 for k, v in times.items()}
        figures[label] = {'numpy_ms': med['numpy'], 'torch_ms': med['torch'],
                          'speedup': med['torch'] / med['numpy']}
    return figures


def main():
    args = parser(__doc__.split('\n')[0]).parse_args()
    cores = len(os.sched_getaffinity(0))
    frames = 1000 if args.quick else 5000
    stream = episode_frames()
    search = laser_search(stream, frames)
    for label, f in search.items():
        print(f"laser search, {label}: numpy {f['numpy_ms']:.3f} ms, torch {f['torch_ms']:.3f} ms "
              f"({f['speedup']:.1f}x)")
    runs = [measure(n, t, frames, stream) for n in NETWORKS for t in sorted({1, cores})]
    for r in runs:
        print(f"{r['network']}, threads {r['threads']}: p50 {r['p50_ms']:.3f} ms, "
              f"p99 {r['p99_ms']:.3f} ms, max {r['max_ms']:.3f} ms over {r['frames']} frames")
    best = {n: min((r for r in runs if r['network'] == n), key=lambda r: r['p99_ms'])
            for n in NETWORKS}
    shipped = best['shipped']
    cfg = load(default_model_path())['config']
    report('policy_latency', {'runs': runs, 'best': best, 'goal_p99_ms': 2.0, 'cores': cores,
                              'laser_search': search,
                              'shipped_encoder': cfg.encoder, 'shipped_hidden': cfg.hidden,
                              'shipped_laser_crop': cfg.laser_crop},
           f"{shipped['p99_ms']:.3f}", 'ms p99',
           f"shipped model ({cfg.encoder} encoder, laser crop {cfg.laser_crop}, hidden {cfg.hidden}), "
           f"batch 1, CPU, "
           f"{shipped['threads']} thread(s); p50 {shipped['p50_ms']:.3f} ms; "
           f"{2.0 / shipped['p99_ms']:.1f}x under the 2 ms goal; the paper's network "
           f"p99 {best['paper']['p99_ms']:.3f} ms")


if __name__ == '__main__':
    main()
