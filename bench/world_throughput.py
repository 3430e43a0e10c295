"""Frames/s of the batched world: fast renderer (numpy path) vs pybullet physics + camera.

Both run N = 32 worlds in one process pinned to one core, random-walk joint targets with the
laser on, tau = 1. Frames/s are per 256-frame episode: one timed reset of all worlds plus 256
times the measured step time. A third figure, pybullet
physics with the fast renderer, splits the pybullet cost into physics and camera.
"""
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'rlp_sim_pkg'))
os.environ.setdefault('OMP_NUM_THREADS', '1')

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from _common import parser, report  # noqa: E402
from rlp_sim_pkg.batched_world import BatchedWorld  # noqa: E402
from rlp_sim_pkg.patterns import LEARNED  # noqa: E402
from rlp_sim_pkg.world import World  # noqa: E402

EPISODE = 256     # frames per episode (docs/design.md section 4)


def measure(reset, step, n, steps):
    """Frames/s over 256-frame episodes: one timed reset plus `steps` timed steps, scaled."""
    t0 = time.perf_counter()
    reset()
    t_reset = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    t_step = (time.perf_counter() - t0) / steps
    return {'frames_per_s': round(n * EPISODE / (t_reset + EPISODE * t_step), 1),
            'step_only_frames_per_s': round(n / t_step, 1),
            'reset_s': round(t_reset, 4), 'step_s': round(t_step, 6)}


def batched(renderer, n, steps, rng):
    bw = BatchedWorld(n, renderer=renderer)
    state = {}

    def reset():
        state['q'] = bw.reset(range(n), 1.0, [LEARNED[i % len(LEARNED)] for i in range(n)]).joints

    def step():
        state['q'] = state['q'] + rng.uniform(-0.01, 0.01, state['q'].shape)
        bw.step(state['q'], True)
    try:
        return measure(reset, step, n, steps)
    finally:
        bw.close()


def worlds_fast_render(n, steps, rng):
    """pybullet physics and ray test, fast renderer: N `World(renderer='fast')`."""
    worlds = [World(renderer='fast') for _ in range(n)]
    state = {}

    def reset():
        state['q'] = np.stack([w.reset(i, 1.0, LEARNED[i % len(LEARNED)]).joints
                               for i, w in enumerate(worlds)])

    def step():
        state['q'] = state['q'] + rng.uniform(-0.01, 0.01, state['q'].shape)
        np.stack([w.step(state['q'][i], True).image for i, w in enumerate(worlds)])
    try:
        return measure(reset, step, n, steps)
    finally:
        for w in worlds:
            w.close()


def main():
    args = parser(__doc__).parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    cv2.setNumThreads(1)
    n = 32
    fast_steps, pb_steps = (256, 12) if args.quick else (1024, 64)
    rng = np.random.default_rng(0)
    fast = batched('fast', n, fast_steps, rng)
    pyb = batched('pybullet', n, pb_steps, rng)
    mixed = worlds_fast_render(n, pb_steps, rng)
    ratio = fast['frames_per_s'] / pyb['frames_per_s']
    detail = {'fast': fast, 'pybullet_camera': pyb, 'pybullet_physics_fast_render': mixed}
    fast, pyb_fps = fast['frames_per_s'], pyb['frames_per_s']
    figures = {
        'worlds': n, 'image': '3x96x96 uint8 RGB', 'tau': 1.0, 'cores': 1,
        'episode_frames': EPISODE,
        'fast_frames_per_s': fast,
        'pybullet_camera_frames_per_s': pyb_fps,
        'ratio_fast_over_pybullet_camera': round(ratio, 2),
        'detail': detail,
        'goals': {'fast_frames_per_s': 4000, 'ratio': 15},
        'quick': bool(args.quick),
    }
    report('world_throughput', figures, f'{fast:.0f}', 'frames/s',
           f'fast renderer, N={n}, 1 core; pybullet camera {pyb_fps:.0f} frames/s; '
           f'{ratio:.1f}x')


if __name__ == '__main__':
    main()
