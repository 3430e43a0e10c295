"""A PPO training minibatch (forward and backward, bf16 autocast as training runs it) with the
encoder's convolution weights channels_last, as Agent keeps them, against the plain (NCHW)
layout, the path before. Both layouts compute the same numbers (tests/test_policy_networks.py);
oneDNN's own layout saves a reorder of every activation to and from it. Minibatches of the
two are interleaved so that both see the same machine; the median over the repeats counts.
Networks: the paper's (conv encoder) and the from-scratch recipe's (keypoints, 24 px window on
the dot), on real I_reduce frames, at 1 torch thread and at all the cores.
"""
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402
from policy_latency import episode_frames  # noqa: E402

from rlp_policy_pkg.config import recipe  # noqa: E402
from rlp_policy_pkg.networks import Agent  # noqa: E402

NETWORKS = {'paper': lambda: recipe('paper'),
            'keypoints_crop24': lambda: recipe('paper', encoder='keypoints', laser_crop=24,
                                               input_norm=True, hidden=64)}


def agents(cfg):
    """The same weights twice: channels_last (Agent's) and plain."""
    torch.manual_seed(0)
    fast = Agent(cfg).set_precision('bf16')
    plain = Agent(cfg).set_precision('bf16')
    plain.load_state_dict(fast.state_dict())
    for m in plain.cnn.modules():
        if isinstance(m, torch.nn.Conv2d):
            m.weight.data = m.weight.data.contiguous()
    return {'channels_last': fast, 'plain': plain}


def minibatch(cfg, frames):
    t, b = cfg.seq_len, cfg.minibatch_frames // cfg.seq_len
    obs = torch.as_tensor(np.stack([frames[np.arange(t) % len(frames), 0]] * b, 1))
    starts = torch.zeros(t, b, dtype=torch.bool)
    starts[0] = True
    return obs, torch.randn(t, b, 25), torch.randn(t, b, 4), starts, torch.ones(t, b, 4)


def step(agent, batch):
    obs, priv, action, starts, mask = batch
    logp, _, q = agent.evaluate(obs, priv, action, starts, mask, agent.initial_state(obs.shape[1]))
    (logp.mean() + q.mean()).backward()


def measure(name, threads, repeats, frames):
    torch.set_num_threads(threads)
    cfg = NETWORKS[name]()
    pair, batch = agents(cfg), minibatch(cfg, frames)
    times = {k: [] for k in pair}
    for agent in pair.values():
        step(agent, batch)                                    # warm-up
    for _ in range(repeats):
        for k, agent in pair.items():
            t0 = time.perf_counter()
            step(agent, batch)
            times[k].append(time.perf_counter() - t0)
    med = {k: float(np.median(v)) for k, v in times.items()}
    return {'network': name, 'threads': threads, 'repeats': repeats,
            'frames_per_minibatch': cfg.minibatch_frames,
            'channels_last_s': med['channels_last'], 'plain_s': med['plain'],
            'speedup': med['plain'] / med['channels_last']}


def main():
    args = parser(__doc__.split('\n')[0]).parse_args()
    cores = len(os.sched_getaffinity(0))
    repeats = 3 if args.quick else 10
    frames = episode_frames()
    runs = [measure(n, t, repeats, frames) for n in NETWORKS for t in sorted({1, cores})]
    for r in runs:
        print(f"{r['network']}, {r['threads']} thread(s): channels_last {r['channels_last_s'] * 1e3:.0f} ms, "
              f"plain {r['plain_s'] * 1e3:.0f} ms a minibatch of {r['frames_per_minibatch']} frames "
              f"({r['speedup']:.2f}x)")
    head = max((r for r in runs if r['network'] == 'keypoints_crop24'), key=lambda r: r['threads'])
    paper = next(r for r in runs if r['network'] == 'paper' and r['threads'] == head['threads'])
    report('encoder_layout', {'runs': runs, 'cores': cores, 'load_average': os.getloadavg()},
           f"{head['speedup']:.2f}", 'x',
           f"channels_last over plain convolution weights, a training minibatch of the "
           f"from-scratch recipe's network, {head['threads']} threads, in the same run; the paper's "
           f"network: {paper['speedup']:.2f}x")


if __name__ == '__main__':
    main()
