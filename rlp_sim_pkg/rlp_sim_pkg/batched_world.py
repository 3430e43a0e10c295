"""N worlds stepped together in one process: what the training environment is built on.

    bw = BatchedWorld(32)                                  # renderer='fast' or 'pybullet'
    out = bw.reset(seeds=range(32), taus=0.5, patterns='circle')
    out = bw.step(targets, laser)        # targets (N, 2) pan/tilt rad, laser (N,) bool
    out.frames                           # (N, 3, H, W) uint8, channels R, G, B

renderer='fast' runs without pybullet: scenes are numpy (scene.py), the joints follow the
motion law pybullet's position motor obeys (motion.py, held to pybullet by a test), the beam
meets the board analytically and frames are the per-episode static picture plus the dot.
renderer='pybullet' steps N `World`s (pybullet physics, ray test and camera) instead: the
reference, and the baseline of bench/world_throughput.py. Both return the same BatchStep.
"""
import dataclasses

import numpy as np

from rlp_description import kinematics as K

from . import patterns as P
from .fast_renderer import FastRenderer, dot_outlines, draw_dots
from .geometry import base_to_world
from .ground_truth import Coverage
from .motion import track
from .patterns import BOARD_SIZE
from .scene import sample_scene
from .state import laser_point, scene_part
from .world import RENDERERS, World


@dataclasses.dataclass
class BatchStep:
    """One frame of N worlds; row i belongs to world i."""
    frames: np.ndarray       # (N, 3, H, W) uint8 RGB
    joints: np.ndarray       # (N, 2) pan, tilt rad
    velocities: np.ndarray   # (N, 2) rad/s
    states: np.ndarray       # (N, 25) privileged state (state.py)
    hits: np.ndarray         # (N, 2) dot centre in plane coordinates (m), NaN without a dot
    laser: np.ndarray        # (N,) bool
    remaining: np.ndarray    # (N,) true remaining ratio
    index: np.ndarray        # (N,) frame number within each episode


def per_env(value, n, name):
    """A scalar, string or pattern (None too) for all n envs, or a sequence of n values."""
    if isinstance(value, (str, P.Pattern)) or np.ndim(value) == 0:
        return [value] * n
    value = list(value)
    if len(value) != n:
        raise ValueError(f'{name}: expected {n} values, got {len(value)}')
    return value


class BatchedWorld:
    """N independent scenes, each reset with its own seed, tau and pattern."""

    def __init__(self, n, width=96, height=96, renderer='fast'):
        if renderer not in RENDERERS:
            raise ValueError(f'renderer must be one of {RENDERERS}, got {renderer!r}')
        self.n, self.width, self.height, self.renderer = int(n), int(width), int(height), renderer
        self.scenes = [None] * self.n
        self.index = np.zeros(self.n, int)
        self.laser = np.zeros(self.n, bool)
        if renderer == 'pybullet':
            self.worlds = [World(width, height, 'pybullet') for _ in range(self.n)]
            self._last = [None] * self.n          # each world's latest Frame
            return
        self.q = np.zeros((self.n, 2))
        self.v = np.zeros((self.n, 2))
        self.targets = np.zeros((self.n, 2))
        self._base = np.zeros((self.n, height, width, 3), np.uint8)
        self._img = np.zeros_like(self._base)
        self._hom = np.tile(np.eye(3), (self.n, 1, 1))
        self._origin = np.zeros((self.n, 3))        # beam origin, world
        self._yaw = np.zeros(self.n)
        self._centre = np.zeros((self.n, 3))        # board centre
        self._axes = np.zeros((self.n, 3, 3))       # board x, y, normal as columns
        self._scene_state = np.zeros((self.n, 18))
        self._coverage = [None] * self.n

    def close(self):
        for w in getattr(self, 'worlds', []):
            w.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- episodes -----------------------------------------------------------------------
    def reset(self, seeds, taus=0.0, patterns='circle', indices=None):
        """Reset the worlds in `indices` (default all) with per-world seeds, taus, patterns."""
        indices = list(range(self.n)) if indices is None else [int(i) for i in indices]
        seeds = per_env(seeds, len(indices), 'seeds')
        taus = per_env(taus, len(indices), 'taus')
        patterns = per_env(patterns, len(indices), 'patterns')
        for i, seed, tau, pat in zip(indices, seeds, taus, patterns):
            self._reset_one(i, int(seed), float(tau), pat)
        return self._output()

    def _reset_one(self, i, seed, tau, pattern):
        self.index[i] = 0
        self.laser[i] = False
        if self.renderer == 'pybullet':
            self._last[i] = self.worlds[i].reset(seed, tau, pattern)
            self.scenes[i] = self.worlds[i].scene
            return
        pat = P.resolve(pattern)
        s = sample_scene(seed, tau, pattern if isinstance(pattern, str) else pat.name,
                         self.width, self.height)
        self.scenes[i] = s
        self.q[i] = s.initial_joints()
        self.v[i] = 0.0
        self.targets[i] = self.q[i]
        self._base[i] = FastRenderer(s, pat).base
        self._hom[i] = s.board_homography()
        self._origin[i] = base_to_world(K.TILT_ORIGIN, s.base_position, s.base_yaw)
        self._yaw[i] = s.base_yaw
        self._centre[i] = s.board_position
        self._axes[i] = s.board_rotation
        self._scene_state[i] = scene_part(s)
        self._coverage[i] = Coverage(pat, s)

    # ---- stepping -----------------------------------------------------------------------
    def step(self, targets=None, laser=None):
        """One 20 Hz frame for every world: joint targets (N, 2) rad, laser (N,) bool."""
        if any(s is None for s in self.scenes):
            raise RuntimeError('reset() every world first')
        if laser is not None:
            self.laser[:] = np.broadcast_to(np.asarray(laser, bool), (self.n,))
        if targets is not None:
            targets = np.broadcast_to(np.asarray(targets, float), (self.n, 2))
        self.index += 1
        if self.renderer == 'pybullet':
            for i, w in enumerate(self.worlds):
                self._last[i] = w.step(None if targets is None else targets[i], self.laser[i])
            return self._output()
        if targets is not None:
            self.targets[:] = targets
        self.q, self.v = track(self.q, self.targets)
        return self._output()

    # ---- observation --------------------------------------------------------------------
    def _output(self):
        if self.renderer == 'pybullet':
            f = self._last
            return BatchStep(np.stack([x.image.transpose(2, 0, 1) for x in f]),
                             np.stack([x.joints for x in f]), np.stack([x.velocities for x in f]),
                             np.stack([x.state for x in f]), np.stack([x.hit for x in f]),
                             self.laser.copy(), np.array([x.remaining for x in f]),
                             self.index.copy())
        direction = base_to_world(K.beam_direction(self.q[:, 0], self.q[:, 1]),
                                    np.zeros(3), self._yaw)
        normal = self._axes[:, :, 2]
        lp = laser_point(self._origin, direction, self._centre, normal)
        xy = np.einsum('nij,ni->nj', self._axes[:, :, :2], lp - self._centre)
        denom = np.sum(direction * normal, axis=1)
        front = np.sum((self._centre - self._origin) * normal, axis=1) * denom > 0
        on_board = front & np.all(np.abs(xy) <= BOARD_SIZE / 2, axis=1)
        shown = self.laser & on_board
        hits = np.where(shown[:, None], xy, np.nan)

        np.copyto(self._img, self._base)
        idx = np.nonzero(shown)[0]
        if len(idx):
            draw_dots(self._img, dot_outlines(self._hom[idx], xy[idx]), idx)
            for i in idx:
                self._coverage[i].cover(xy[i])
        states = np.concatenate([self.q, self.v, self._scene_state, lp], axis=1)
        return BatchStep(np.ascontiguousarray(self._img.transpose(0, 3, 1, 2)), self.q.copy(),
                         self.v.copy(), states, hits, self.laser.copy(),
                         np.array([c.remaining for c in self._coverage]), self.index.copy())
