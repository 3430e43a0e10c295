"""SPREnv: one SPR environment as a gymnasium.Env (SPRVectorEnv with one env inside).

    env = SPREnv(pattern='circle', tau=0.0)
    obs, info = env.reset(seed=0)                    # obs (3, 96, 96) uint8: I_reduce
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Semantics are SPRVectorEnv's (vector_env.py): action (dx, dy, dz, tau), the tau step of
tau_mode='policy', privileged state in info['state']. Unlike the vector env it does not
reset itself: after an episode ends, call reset() as with any gymnasium.Env.
reset(options=...) may give 'pattern' (a name, superformula spec or PNG path), 'tau'
(randomization level in [0, 1]) and 'seed' (the scene seed) for that episode.
info is the vector env's, row 0; info['laser_pixel'] and info['next_pixel'] are None while
no laser is seen.
"""
import gymnasium as gym
import numpy as np

from rlp_description.episodes import EPISODE_FRAMES
from rlp_description.image_msgs import IMAGE_SIZE
from rlp_sim_pkg.patterns import LEARNED

from .vector_env import SPRVectorEnv


class SPREnv(gym.Env):
    metadata = {'render_modes': ['rgb_array'], 'render_fps': 20}

    def __init__(self, pattern=None, *, patterns=LEARNED, tau=0.0, tau_mode='fixed',
                 renderer='fast', max_steps=EPISODE_FRAMES, render_mode=None):
        self.observation_space = gym.spaces.Box(0, 255, (3, IMAGE_SIZE, IMAGE_SIZE), np.uint8)
        self.action_space = gym.spaces.Box(-np.inf, np.inf, (4,), np.float32)
        self.render_mode = render_mode
        self.vec = SPRVectorEnv(1, patterns=[pattern] if pattern else patterns, tau=tau,
                                tau_mode=tau_mode, renderer=renderer, max_steps=max_steps,
                                autoreset=False)
        self._obs = None

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = dict(options or {})
        vec_options = {k: options[k] for k in ('pattern', 'tau', 'seed') if k in options}
        obs, info = self.vec.reset(seed=seed, options=vec_options)
        self._obs = obs[0]
        return self._obs, _single(info)

    def step(self, action):
        if self._obs is None:
            raise RuntimeError('call reset() before step()')
        obs, reward, terminated, truncated, info = self.vec.step(
            np.asarray(action, np.float32).reshape(1, 4))
        self._obs = obs[0]
        step_info = _single({k: v for k, v in info.items()
                             if k not in ('final_obs', 'final_state', '_final_obs', '_episode')})
        if not (terminated[0] or truncated[0]):
            del step_info['episode']
        return self._obs, float(reward[0]), bool(terminated[0]), bool(truncated[0]), step_info

    def render(self):
        """The current observation as an H x W x 3 RGB image."""
        if self._obs is None:
            return np.zeros((IMAGE_SIZE, IMAGE_SIZE, 3), np.uint8)
        return np.ascontiguousarray(self._obs.transpose(1, 2, 0))

    def close(self):
        self.vec.close()


def _single(info):
    info = _first(info)
    for key in ('laser_pixel', 'next_pixel'):
        if key in info and not np.isfinite(info[key]).all():
            info[key] = None                # not seen (the vector env's NaN)
    return info


def _first(info):
    """Row 0 of every array in a (nested) info dict."""
    return {k: _first(v) if isinstance(v, dict) else _scalar(v[0]) for k, v in info.items()}


def _scalar(x):
    return x.item() if isinstance(x, np.generic) else x
