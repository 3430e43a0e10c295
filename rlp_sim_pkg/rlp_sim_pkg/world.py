"""One RLP world in pybullet (DIRECT): the reference model and sim_node's simulator.

    world = World()                                   # renderer='pybullet' or 'fast'
    frame = world.reset(seed=1, tau=0.5, pattern='starfish1')
    frame = world.step(targets=(pan, tilt), laser=True)    # one 20 Hz frame = 12 x 240 Hz

pybullet holds the robot (position motors), the board, background and dot, and answers the
beam's ray test. Images are RGB uint8 (height, width, 3).

The camera sees only the board, the background and the dot, so the pybullet renderer draws
the static picture once per episode, 4x supersampled (pybullet_scene.camera_image), and per
frame only the dot: the frame's pixels that pybullet's segmentation gives to the dot body
are pasted over the static picture. The fast renderer works the same way.
"""
import dataclasses

import numpy as np
import pybullet as p

from . import patterns as P
from .fast_renderer import FastRenderer, SUPERSAMPLE
from .ground_truth import Coverage
from .motion import SUBSTEPS, DT
from .pybullet_scene import PybulletScene, camera_image
from .robot import Robot
from .scene import sample_scene
from .state import STATE_DIM, laser_point, scene_part
from .textures import board_texture, scene_background

RENDERERS = ('pybullet', 'fast')


@dataclasses.dataclass
class Frame:
    """What one frame gives: the image and everything the simulator knows."""
    image: np.ndarray          # (H, W, 3) uint8 RGB
    joints: np.ndarray         # (2,) pan, tilt rad
    velocities: np.ndarray     # (2,) rad/s
    state: np.ndarray          # (25,) privileged state, see state.py
    hit: np.ndarray            # (2,) dot centre in plane coordinates (m); NaN when no dot
    laser: bool                # laser on
    remaining: float           # true remaining ratio of the pattern
    index: int                 # frame number in the episode (0 after reset)


class World:
    """A pybullet DIRECT client with the RLP, the board, the background and the dot."""

    def __init__(self, width=96, height=96, renderer='pybullet'):
        if renderer not in RENDERERS:
            raise ValueError(f'renderer must be one of {RENDERERS}, got {renderer!r}')
        self.width, self.height, self.renderer = int(width), int(height), renderer
        self.client = p.connect(p.DIRECT)
        self.scene = None

    def close(self):
        if self.client is not None:
            p.disconnect(self.client)
            self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- episode ------------------------------------------------------------------------
    def reset(self, seed=0, tau=0.0, pattern='circle'):
        """New scene from (seed, tau, pattern); the beam rests on the start dot, laser off."""
        self.pattern = P.resolve(pattern)
        self.scene = sample_scene(seed, tau, pattern if isinstance(pattern, str)
                                  else self.pattern.name, self.width, self.height)
        s = self.scene
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(DT, physicsClientId=c)
        self.robot = Robot(c, s.base_position, s.base_yaw)
        self.robot.reset_joints(*s.initial_joints())
        if self.renderer == 'pybullet':
            self.bodies = PybulletScene(c, s, board_texture(s, self.pattern), scene_background(s))
            self.bodies.show_dot(None)
            self.static_image = camera_image(c, s, supersample=SUPERSAMPLE)
        else:     # pybullet still answers the ray test; the textures stay a texel each
            self.bodies = PybulletScene(c, s, np.full((1, 1, 3), 255, np.uint8),
                                        np.zeros((1, 1, 3), np.uint8))
            self.fast = FastRenderer(s, self.pattern)
        self._scene_state = scene_part(s)
        self.coverage = Coverage(self.pattern, s)
        self.laser = False
        self.index = 0
        self.targets = np.array(s.initial_joints())
        return self._frame()

    def step(self, targets=None, laser=None):
        """Advance one frame: joint targets (pan, tilt) rad (clamped), laser on/off."""
        if self.scene is None:
            raise RuntimeError('reset() first')
        if targets is not None:
            self.targets = np.asarray(targets, float).reshape(2)
            self.robot.command(*self.targets)
        if laser is not None:
            self.laser = bool(laser)
        for _ in range(SUBSTEPS):
            p.stepSimulation(physicsClientId=self.client)
        self.index += 1
        return self._frame()

    # ---- observation --------------------------------------------------------------------
    def beam_hit(self):
        """World point where the beam meets the board (pybullet ray test), or None."""
        origin, direction = self.robot.beam()
        return self.bodies.ray(origin, direction)

    def render(self, hit_world=None):
        """The camera image with the dot at hit_world (world point or None)."""
        if self.renderer == 'pybullet':
            self.bodies.show_dot(hit_world)
            img = self.static_image.copy()
            if hit_world is not None:
                frame, seg = camera_image(self.client, self.scene, segmentation=True)
                dot = seg == self.bodies.dot
                img[dot] = frame[dot]
            return img
        hit = None if hit_world is None else self.scene.world_to_plane(hit_world)
        return self.fast.render(hit)

    def _frame(self):
        q, v = self.robot.joints()
        origin, direction = self.robot.beam()
        shown = self.bodies.ray(origin, direction) if self.laser else None
        hit = np.full(2, np.nan) if shown is None else self.scene.world_to_plane(shown)
        if shown is not None:
            self.coverage.cover(hit)
        lp = laser_point(origin, direction, self.scene.board_position,
                         self.scene.board_rotation[:, 2])
        state = np.concatenate([q, v, self._scene_state, lp])
        assert state.shape == (STATE_DIM,)
        return Frame(self.render(shown), q, v, state, hit, self.laser,
                     self.coverage.remaining, self.index)
