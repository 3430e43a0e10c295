"""The servo baseline: an uncalibrated image-based visual servo that traces the pattern.

No training, no camera or robot model. It sees what the RL policy sees, the PRR image
I_reduce, and works in pixels:

  1. laser and pattern: the red dot's centroid p and the dark (unreduced) pattern pixels,
     found in I_reduce with PRR's own masks (board from the episode's first image);
  2. image Jacobian J (2 x 2) from the action (dy, dz) to the dot's pixel motion, first
     measured by small probing moves, then corrected every frame by Broyden's update
         J <- J + alpha (dp - J du) du^T / (du^T du);
  3. target: the nearest unreduced pattern pixel, preferring pixels ahead of the current
     heading (so it follows the curve instead of turning back), then the centre of the
     stroke around it; the action is du = J^-1 (target - p), scaled into the +-4 box.

The first action component (dx, depth in rlp_base) moves the dot very little and stays 0.
"""
from dataclasses import dataclass, field

import cv2
import numpy as np

from rlp_perception_pkg.prr import PRRParams, laser_mask, pattern_mask, plane_mask

from .actions import ACTION_CLIP


@dataclass
class ServoParams:
    probe: float = 4.0           # action units of each probing move (1 cm of x^d)
    probe_frames: int = 2        # frames per probed axis
    broyden_rate: float = 0.5    # alpha of the Broyden update
    min_update: float = 1.0      # |du| below this: too small to learn J from
    ahead_weight: float = 0.6    # cost = distance - ahead_weight * (progress along heading)
    stroke_radius: float = 2.0   # px: the target is the centroid of pattern pixels this near
    heading_memory: float = 0.5  # heading <- normalize(m * heading + (1 - m) * motion)
    ink_value_max: int = 200     # pattern pixels: max(R, G, B) <= this. Above PRR's 100, so
    #                              the grey fringes of strokes are chased too (ground truth
    #                              counts them; PRR's remaining ratio does not)
    board_margin: int = 2        # px of the board's rim never targeted


@dataclass
class _Track:
    """What the servo remembers about one env's episode."""
    plane: np.ndarray = None
    inner: np.ndarray = None
    jacobian: np.ndarray = None
    probes: list = field(default_factory=list)   # dot positions seen during probing
    last_p: np.ndarray = None
    last_u: np.ndarray = None
    heading: np.ndarray = None                   # unit direction of recent dot motion


class Servo:
    """The controller for N envs; act() takes N observations and returns (N, 4) actions."""

    def __init__(self, params=ServoParams()):
        self.params = params
        self.tracks = []
        self._ink = PRRParams(pattern_val_max=params.ink_value_max)

    def reset(self, n):
        """Forget everything; n envs start episodes."""
        self.tracks = [_Track() for _ in range(int(n))]

    def act(self, obs, info=None):
        obs = np.asarray(obs)
        n = len(obs)
        if len(self.tracks) != n:
            self.reset(n)
        info = info or {}
        starts = np.asarray(info.get('episode_start', np.zeros(n, bool)), bool)
        tau_steps = np.asarray(info.get('tau_step', np.zeros(n, bool)), bool)
        actions = np.zeros((n, 4), np.float32)
        for i in range(n):
            if starts[i] or tau_steps[i]:
                self.tracks[i] = _Track()
            if tau_steps[i]:
                continue             # blank observation; tau action 0 (sigmoid 0.5)
            actions[i, 1:3] = self._act_one(self.tracks[i], obs[i].transpose(1, 2, 0))
        return actions

    def probing(self):
        """(n,) bool: envs whose image Jacobian is not measured yet. Their moves must be
        executed as the servo gives them, or it measures the Jacobian wrong."""
        return np.array([t.jacobian is None for t in self.tracks], bool)

    def executed(self, actions, envs):
        """The position actions (n, 4) run instead of the servo's own in the envs of the mask
        `envs`: Broyden's update then learns from the moves that really happened."""
        for i in np.nonzero(envs)[0]:
            t = self.tracks[i]
            if t.last_u is not None:
                t.last_u = actions[i, 1:3].astype(np.float64)

    # ---- one env ---------------------------------------------------------------------
    def _act_one(self, t, image):
        image = np.ascontiguousarray(image)
        if t.plane is None:
            t.plane = plane_mask(image)
            # targets keep off the board's edge, where board and background pixels mix
            size = 2 * self.params.board_margin + 1
            t.inner = cv2.erode(t.plane, np.ones((size, size), np.uint8))
        p = _centroid(laser_mask(image, t.plane))
        if p is None:
            if t.last_p is None or t.jacobian is None:
                t.last_u = None
                return np.zeros(2)        # laser not seen yet (off in the first frame)
            p = t.last_p + t.jacobian @ t.last_u       # predicted where it went
        elif t.jacobian is not None and t.last_p is not None and t.last_u is not None:
            if np.linalg.norm(t.last_u) >= self.params.min_update:
                self._broyden(t, p - t.last_p, t.last_u)
                self._turn(t, p - t.last_p)

        if t.jacobian is None:
            u = self._probe(t, p)
            if u is not None:
                t.last_p, t.last_u = p, u
                return u
        u = self._follow(t, image, p)
        t.last_p, t.last_u = p, u
        return u

    def _probe(self, t, p):
        """Probing moves along -dy then -dz (towards the board's middle in the nominal
        set-up); returns the next move, or None once J is measured."""
        k, a = self.params.probe_frames, self.params.probe
        t.probes.append(p)
        step = len(t.probes) - 1
        if step < 2 * k:
            return np.array([-a, 0.0]) if step < k else np.array([0.0, -a])
        p0, p1, p2 = t.probes[0], t.probes[k], t.probes[2 * k]
        j = np.stack([(p1 - p0) / (-a * k), (p2 - p1) / (-a * k)], axis=1)
        if abs(np.linalg.det(j)) < 1e-6:      # dot did not move: start over from here
            t.probes = [p]
            return np.array([-a, 0.0])
        t.jacobian = j
        return None

    def _broyden(self, t, dp, du):
        """Rank-one correction of J so that J du moves toward the observed dp."""
        j = t.jacobian + self.params.broyden_rate * np.outer(dp - t.jacobian @ du, du) / (du @ du)
        # a noisy centroid must not make J (nearly) singular or flip it
        if abs(np.linalg.det(j)) > 0.2 * abs(np.linalg.det(t.jacobian)):
            t.jacobian = j

    def _turn(self, t, dp):
        """Follow the dot's motion dp with a smoothed heading."""
        motion = dp / (np.linalg.norm(dp) + 1e-9)
        m = self.params.heading_memory
        h = motion if t.heading is None else m * t.heading + (1 - m) * motion
        t.heading = h / (np.linalg.norm(h) + 1e-9)

    def _follow(self, t, image, p):
        """The move toward the stroke ahead: nearest unreduced pixel, heading-biased."""
        ys, xs = np.nonzero(pattern_mask(image, t.inner, self._ink))
        if len(xs) == 0:
            return np.zeros(2)                      # nothing left to reduce
        pts = np.stack([xs, ys], axis=1).astype(np.float64)
        rel = pts - p
        dist = np.hypot(rel[:, 0], rel[:, 1])
        cost = dist
        if t.heading is not None:
            cost = dist - self.params.ahead_weight * (rel @ t.heading)
        q = pts[np.argmin(cost)]
        near = np.hypot(*(pts - q).T) <= self.params.stroke_radius
        goal = pts[near].mean(axis=0)
        u = np.linalg.solve(t.jacobian, goal - p)
        scale = np.max(np.abs(u)) / ACTION_CLIP
        return u / scale if scale > 1.0 else u


def _centroid(mask):
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    return np.array([xs.mean(), ys.mean()])
