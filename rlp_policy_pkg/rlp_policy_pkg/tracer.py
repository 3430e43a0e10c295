"""A tracing episode without ROS (docs/design.md section 6): policy_node feeds it one image a frame.

On the first image, x^d_0 is put on the current beam 0.8 m out (as in training); every image
then gives one action, x^d += eta * clip(d), and IK gives the joint targets. After
`episode_frames` images (0: no limit) the episode is over. A non-finite action or command
is not commanded (docs/safety.md): step() says why, and x^d stays where it was.
"""
import numpy as np

from rlp_description import kinematics as K

from .actions import initial_target, integrate
from .observation import step_info


class Tracer:

    def __init__(self, policy, episode_frames):
        self.policy, self.episode_frames = policy, episode_frames
        self.active = False          # an episode is running
        self.first = False           # the next image is the episode's first
        self.frames = 0
        self.episodes = 0
        self.xd = None               # x^d in rlp_base

    def start(self):
        self.policy.reset(1)
        self.active, self.first, self.frames = True, True, 0
        self.episodes += 1

    def step(self, obs, joints):
        """One frame: ((pan, tilt), None) to command, or (None, (reason, detail)) for a frame
        that gets no command. `joints` (pan, tilt) of this frame set x^d_0 on the first."""
        start = self.first
        if start:
            self.first = False
            self.xd = initial_target(joints)
            if self.policy.uses_tau_step:       # an SDC policy first sees the blank tau step
                self.policy.act(np.zeros_like(obs), step_info(True, True))
        action = self.policy.act(obs, step_info(start and not self.policy.uses_tau_step, False))[0]
        self.frames += 1
        if self.episode_frames and self.frames >= self.episode_frames:
            self.active = False
        xd = integrate(self.xd, action)
        pan, tilt = K.aim(xd)
        if not np.all(np.isfinite(action)):
            return None, ('action', f'non-finite action {action.tolist()}')
        if not np.all(np.isfinite([pan, tilt, *xd])):
            return None, ('command', f'non-finite command {[pan, tilt]} for x^d {xd.tolist()}')
        self.xd = xd
        return (float(pan), float(tilt)), None
