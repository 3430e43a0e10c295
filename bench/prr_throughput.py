"""PRR plus the SPR reward per 96 x 96 frame, on one core: single frame and batched (N = 32).

Goals (issue 4): at most 100 us per frame single, at least 15000 frames/s batched. The
baseline is the literal reading of Algorithm 1, which recomputes the plane mask (lines
1-4) for every frame; PRR computes it once per episode.
"""
import os
import pathlib
import sys
import time

import cv2
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_perception_pkg'))

from _common import parser, report  # noqa: E402
from rlp_perception_pkg import prr, synthetic  # noqa: E402
from rlp_perception_pkg.reward import SPRReward  # noqa: E402

BATCH = 32
FRAMES = 64  # distinct frames per environment, cycled


def one_core():
    cv2.setNumThreads(1)
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def episode_frames(seed):
    """A first frame and FRAMES frames with the dot going round the circle pattern."""
    scene = synthetic.random_scene(seed, tau=1.0)
    first = scene.render(dot_uv=(-0.15, 0.15))
    angles = np.linspace(0, 2 * np.pi, FRAMES, endpoint=False)
    return first, np.stack([scene.render(dot_uv=(0.12 * np.cos(a), 0.12 * np.sin(a)))
                            for a in angles])


def timed(fn, seconds, window=0.05):
    """Seconds per call of fn: the best of short windows over `seconds`. On a shared
    machine other processes steal whole windows; the best one is the code's own cost."""
    fn()
    best, end = float('inf'), time.perf_counter() + seconds
    while time.perf_counter() < end:
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < window:
            fn()
            calls += 1
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def main():
    args = parser(__doc__).parse_args()
    seconds = 2.0 if args.quick else 10.0
    one_core()
    episodes = [episode_frames(seed) for seed in range(BATCH)]

    single, reward1 = prr.PRR(), SPRReward(1)
    first, frames = episodes[0]
    single.reset(first)
    reward1.reset()
    k = iter(range(10 ** 12))

    def single_step():
        r = single.step(frames[next(k) % FRAMES])
        reward1.step(r.laser_px, r.overlap_px)

    batch, rewardn = prr.BatchPRR(BATCH), SPRReward(BATCH)
    batch.reset(np.stack([e[0] for e in episodes]))
    rewardn.reset()
    stacks = np.stack([e[1] for e in episodes], axis=1)  # FRAMES x N x H x W x 3

    def batch_step():
        r = batch.step(stacks[next(k) % FRAMES])
        rewardn.step(r.laser_px, r.overlap_px)

    def literal_step():
        frame = frames[next(k) % FRAMES]
        prr.laser_mask(frame, prr.plane_mask(frame))

    single_us = timed(single_step, seconds) * 1e6
    batch_fps = BATCH / timed(batch_step, seconds)
    literal_us = timed(literal_step, seconds / 2) * 1e6
    reset_us = timed(lambda: single.reset(first), seconds / 4) * 1e6
    figures = {
        'single_us_per_frame': round(single_us, 2),
        'single_frames_per_s': round(1e6 / single_us),
        'batched_frames_per_s': round(batch_fps),
        'batch_size': BATCH,
        'batched_us_per_frame': round(1e6 / batch_fps, 2),
        'batched_speedup_over_single': round(batch_fps * single_us / 1e6, 2),
        'literal_algorithm1_us_per_frame': round(literal_us, 2),
        'single_speedup_over_literal': round(literal_us / single_us, 2),
        'reset_us': round(reset_us, 1),
        'goals': {'single_us_per_frame_max': 100, 'batched_frames_per_s_min': 15000},
        'frame': '96x96 rgb8, synthetic fast-render scene at tau = 1',
        'one_core': True, 'quick': args.quick,
    }
    report('prr_throughput', figures, figures['batched_frames_per_s'], 'frames/s',
           f'batched N={BATCH}, one core; single {single_us:.1f} us/frame, '
           f'{figures["batched_speedup_over_single"]}x single')


if __name__ == '__main__':
    main()
