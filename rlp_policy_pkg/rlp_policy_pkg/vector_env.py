"""SPRVectorEnv: N sequential-pattern-reduction environments stepped together.

    env = SPRVectorEnv(16, tau_mode='policy', seed=0)
    obs, info = env.reset()                       # obs (16, 3, 96, 96) uint8: I_reduce
    obs, reward, terminated, truncated, info = env.step(actions)   # actions (16, 4)

It composes the simulator's BatchedWorld (scene, joints, fast renderer), PRR (the
observation I_reduce), the SPR reward and the analytic IK (docs/design.md sections 4-6):

  action a = (dx, dy, dz, tau), raw policy output
  x^d_t = x^d_{t-1} + ETA * clip(a[:3], -4, 4)      in rlp_base; x^d_0 lies on the
                                                    initial beam, 0.8 m from the tilt axis
  joint targets = clip_to_limits(IK(x^d_t)); the laser is on during episodes

tau_mode='fixed': every episode is drawn at randomization level `env.tau` (settable, for a
curriculum such as LIC) and the reward has no SDC factor.
tau_mode='policy' (SDC): every episode begins with one tau step. Its observation is all
zeros (info['tau_step'] True); the next action's position part is ignored and
tau = sigmoid(a[3]) draws the episode's scene and sets the reward's SDC factor
r_p * (1 - exp(-sdc_gain tau)) (eq. 24: sdc_gain = 20). The tau step returns reward 0 and is
neither terminated nor truncated; its observation is the first real frame of the episode.
Autoreset happens in the same step (as Gymnasium's SAME_STEP mode): when an episode ends,
the returned observation already starts the next one; info['final_obs'] and
info['final_state'] hold the last ones of the ended episode (rows marked by '_final_obs'),
info['episode'] its return 'r', length 'l' (frames, the tau step not counted), final
remaining ratios, tau and 'ended_by' ('off_plane', 'miss_limit' or 'cap'; rows marked by
'_episode'). With autoreset=False an ended env stays as it ended (its later steps change
nothing and return reward 0) until reset().

Every step's info also has: 'state' (N, 25) float32 privileged state for the critic (zeros
at a tau step), 'tau' (N,) the current episode's tau (0 at a tau step), 'tau_step' (N,),
'episode_start' (N,) True where the observation is an episode's first (tau step or first
frame), 'remaining_prr' and 'remaining_gt' (N,) remaining pattern ratios from PRR and from
ground truth, 'laser_pixel' (N, 2) the laser centroid in the observation (NaN if unseen),
'next_pixel' (N, 2) the remaining pattern pixel (PRR's) nearest the laser, NaN when either is
missing (only with next_pixel=True: a target for the optional auxiliary loss, Config.aux_coef;
it costs a search of every env's mask a step), 'pattern' (N,) the
episodes' pattern names.

Each env draws its episodes (pattern, scene seed) from its own generator seeded by
(seed, env index), so a seed fixes every observation. reset(options=...) can fix the
episodes it starts: 'patterns' (one spec or one per env), 'seeds' (scene seeds) and 'tau'
(a level in [0, 1], scalar or per env; in policy mode it replaces the tau action of the
coming tau step, which is how evaluation runs an SDC policy at a chosen tau).
"""
import numpy as np
from gymnasium import spaces

from rlp_description import kinematics as K
from rlp_description.episodes import EPISODE_FRAMES
from rlp_description.image_msgs import IMAGE_SIZE
from rlp_perception_pkg.prr import BatchPRR
from rlp_perception_pkg.reward import SPRReward, reward_params
from rlp_sim_pkg.batched_world import BatchedWorld, per_env
from rlp_sim_pkg.patterns import LEARNED
from rlp_sim_pkg.state import STATE_DIM

# ETA and ACTION_CLIP are re-exported: the action's scale is part of the env's contract
from .actions import ACTION_CLIP, ETA  # noqa: F401
from .actions import initial_target, integrate

TAU_MODES = ('fixed', 'policy')


def nearest_pixels(masks, points):
    """(N, H, W) masks, (N, 2) points (x, y) -> (N, 2): each mask's pixel nearest its point,
    NaN where the point is NaN or the mask empty."""
    out = np.full((len(masks), 2), np.nan)
    for i, (mask, point) in enumerate(zip(masks, points)):
        if not np.isfinite(point).all():
            continue
        ys, xs = np.nonzero(mask)
        if len(xs):
            k = np.argmin((xs - point[0]) ** 2 + (ys - point[1]) ** 2)
            out[i] = xs[k], ys[k]
    return out


def sigmoid(x):
    return 1.0 / (1.0 + np.exp(-np.asarray(x, np.float64)))


class SPRVectorEnv:
    """N SPR environments in one process (see the module docstring)."""

    metadata = {'autoreset_mode': 'SameStep'}

    def __init__(self, num_envs, *, patterns=LEARNED, tau=0.0, tau_mode='fixed', seed=0,
                 renderer='fast', max_steps=EPISODE_FRAMES, autoreset=True, reward='pr_cb_ms',
                 next_pixel=False, sdc_gain=20.0):
        if tau_mode not in TAU_MODES:
            raise ValueError(f'tau_mode must be one of {TAU_MODES}, got {tau_mode!r}')
        self.num_envs = n = int(num_envs)
        self.patterns = [patterns] if isinstance(patterns, str) else list(patterns)
        if not self.patterns:
            raise ValueError('patterns must name at least one pattern')
        self.tau = float(tau)
        self.tau_mode = tau_mode
        self.max_steps = int(max_steps)
        self.autoreset = bool(autoreset)
        self.next_pixel = bool(next_pixel)
        self.single_observation_space = spaces.Box(0, 255, (3, IMAGE_SIZE, IMAGE_SIZE), np.uint8)
        self.single_action_space = spaces.Box(-np.inf, np.inf, (4,), np.float32)
        self.observation_space = spaces.Box(0, 255, (n, 3, IMAGE_SIZE, IMAGE_SIZE), np.uint8)
        self.action_space = spaces.Box(-np.inf, np.inf, (n, 4), np.float32)

        self.world = BatchedWorld(n, IMAGE_SIZE, IMAGE_SIZE, renderer)
        self.prr = BatchPRR(n, IMAGE_SIZE, IMAGE_SIZE)
        self.reward_fn = SPRReward(n, reward_params(reward, max_steps=self.max_steps, sdc_gain=sdc_gain))
        self._seed(seed)
        # per-env episode state
        self.xd = np.zeros((n, 3))                       # x^d in rlp_base
        self.episode_tau = np.zeros(n)
        self.episode_pattern = np.array([''] * n, dtype=object)
        self.tau_step = np.zeros(n, bool)
        self.finished = np.zeros(n, bool)                # ended, waiting (autoreset=False)
        self.initial_pattern = np.zeros((n, IMAGE_SIZE, IMAGE_SIZE), bool)  # PRR's B^pattern
        self._forced = [(None, None, None)] * n          # (pattern, seed, tau) set by reset()
        self._return = np.zeros(n)
        self._length = np.zeros(n, np.int64)
        self._obs = np.zeros((n, 3, IMAGE_SIZE, IMAGE_SIZE), np.uint8)
        self._state = np.zeros((n, STATE_DIM), np.float32)
        self._remaining_prr = np.ones(n)
        self._remaining_gt = np.ones(n)
        self._laser_pixel = np.full((n, 2), np.nan)
        self._needs_reset = True

    def _seed(self, seed):
        self.seed_value = 0 if seed is None else int(seed)
        self.rngs = [np.random.Generator(np.random.PCG64([self.seed_value, i]))
                     for i in range(self.num_envs)]

    # ---- Gymnasium API ----------------------------------------------------------------
    def reset(self, seed=None, options=None):
        """Start an episode in every env. Returns (obs, info)."""
        if seed is not None:
            self._seed(seed)
        options = options or {}
        n = self.num_envs
        pats = per_env(options.get('patterns', options.get('pattern')), n, 'patterns')
        seeds = per_env(options.get('seeds', options.get('seed')), n, 'seeds')
        taus = per_env(options.get('tau'), n, 'tau')
        self._forced = list(zip(pats, seeds, taus))
        self.finished[:] = False
        ids = np.arange(n)
        if self.tau_mode == 'policy':
            # The world needs some scene before it can be stepped; the tau step replaces it.
            self.world.reset(seeds=[0] * n, taus=0.0, patterns='circle')
            self.prr.reset(np.zeros((n, IMAGE_SIZE, IMAGE_SIZE, 3), np.uint8))
            self._begin_tau_step(ids)
        else:
            self._start_episodes(ids, [self.tau if t is None else t for t in taus])
        self._needs_reset = False
        return self._obs.copy(), self._info(np.ones(n, bool))

    def step(self, actions):
        """One frame of every env; see the module docstring for the semantics."""
        if self._needs_reset:
            raise RuntimeError('call reset() before step()')
        n = self.num_envs
        a = np.nan_to_num(np.asarray(actions, np.float64).reshape(n, 4), nan=0.0)
        tau_ids = np.nonzero(self.tau_step)[0]
        run = ~self.tau_step & ~self.finished

        # Position action -> x^d -> IK joint targets (tau-step envs keep theirs).
        self.xd[run] = integrate(self.xd[run], a[run])
        out = self.world.step(K.aim(self.xd), np.ones(n, bool))
        prr = self.prr.step(np.ascontiguousarray(out.frames.transpose(0, 2, 3, 1)))
        rew = self.reward_fn.step(prr.laser_px, prr.overlap_px)

        reward = np.where(run, rew.reward, 0.0).astype(np.float32)
        terminated = rew.terminated & run
        truncated = rew.truncated & run
        self._obs[run] = prr.image[run].transpose(0, 3, 1, 2)
        self._state[run] = out.states[run]
        self._remaining_prr[run] = prr.remaining_px[run] / np.maximum(prr.pattern_px[run], 1)
        self._remaining_gt[run] = out.remaining[run]
        self._laser_pixel[run] = prr.centroid[run]
        self._return += reward
        self._length += run

        done = terminated | truncated
        info_final = self._final_info(done, np.where(done, rew.ended_by(), ''))
        # Tau steps: the tau action draws the scene of the episode about to begin.
        tau = sigmoid(a[tau_ids, 3])
        for k, i in enumerate(tau_ids):
            forced = self._forced[i][2]
            if forced is not None:
                tau[k] = float(np.clip(forced, 0.0, 1.0))
        self.tau_step[tau_ids] = False
        done_ids = np.nonzero(done)[0]
        if not self.autoreset:
            self.finished[done_ids] = True
            done_ids = done_ids[:0]
        if self.tau_mode == 'policy':
            self._start_episodes(tau_ids, tau, sdc=True)
            self._begin_tau_step(done_ids)
        else:
            self._start_episodes(done_ids, [self.tau] * len(done_ids))
        starts = np.zeros(n, bool)
        starts[done_ids] = True
        info = self._info(starts)
        info.update(info_final)
        return self._obs.copy(), reward, terminated, truncated, info

    def close(self):
        self.world.close()

    def set_tau(self, tau):
        """Randomization level of the episodes that start from now on (fixed mode)."""
        self.tau = float(tau)

    # ---- episodes ---------------------------------------------------------------------
    def _draw(self, i):
        """Pattern and scene seed of env i's next episode: forced by reset(), else random."""
        pattern, seed, _ = self._forced[i]
        rng = self.rngs[i]
        drawn_pattern = self.patterns[int(rng.integers(len(self.patterns)))]
        drawn_seed = int(rng.integers(2 ** 31))       # both drawn always: a fixed stream
        return (drawn_pattern if pattern is None else pattern,
                drawn_seed if seed is None else int(seed))

    def _start_episodes(self, ids, taus, sdc=False):
        """Reset the world, PRR and reward of envs `ids`; their obs is the first frame."""
        ids = np.asarray(ids, int)
        if len(ids) == 0:
            return
        draws = [self._draw(i) for i in ids]
        for i in ids:
            self._forced[i] = (None, None, None)
        taus = np.clip(np.asarray(taus, np.float64), 0.0, 1.0)
        out = self.world.reset(seeds=[s for _, s in draws], taus=list(taus),
                               patterns=[p for p, _ in draws], indices=ids)
        frames = np.ascontiguousarray(out.frames[ids].transpose(0, 2, 3, 1))
        images = self.prr.reset(frames, ids)
        self.reward_fn.reset(ids, tau=taus if sdc else None)
        self.xd[ids] = initial_target(out.joints[ids])
        self.episode_tau[ids] = taus
        self.episode_pattern[ids] = [p if isinstance(p, str) else p.name for p, _ in draws]
        self.initial_pattern[ids] = self.prr.pattern[ids] > 0
        self._obs[ids] = images.transpose(0, 3, 1, 2)
        self._state[ids] = out.states[ids]
        self._remaining_prr[ids] = np.where(self.prr.pattern_px[ids] > 0, 1.0, 0.0)
        self._remaining_gt[ids] = out.remaining[ids]
        self._laser_pixel[ids] = self.prr.centroid[ids]
        self._return[ids] = 0.0
        self._length[ids] = 0

    def _begin_tau_step(self, ids):
        """Envs `ids` show the blank observation of a tau step."""
        if len(ids) == 0:
            return
        self.tau_step[ids] = True
        self._obs[ids] = 0
        self._state[ids] = 0.0
        self.episode_tau[ids] = 0.0
        self._remaining_prr[ids] = 1.0
        self._remaining_gt[ids] = 1.0
        self._laser_pixel[ids] = np.nan
        self._return[ids] = 0.0
        self._length[ids] = 0

    # ---- info ---------------------------------------------------------------------------
    def _info(self, starts):
        info = {
            'state': self._state.copy(),
            'tau': self.episode_tau.astype(np.float32),
            'tau_step': self.tau_step.copy(),
            'episode_start': np.asarray(starts, bool).copy(),
            'remaining_prr': self._remaining_prr.astype(np.float32),
            'remaining_gt': self._remaining_gt.astype(np.float32),
            'laser_pixel': self._laser_pixel.copy(),
            'pattern': self.episode_pattern.copy(),
        }
        if self.next_pixel:
            info['next_pixel'] = nearest_pixels(self.prr.pattern, self._laser_pixel)
        return info

    def _final_info(self, done, ended_by):
        """What the ended episodes leave, taken before autoreset overwrites it."""
        return {
            'final_obs': self._obs.copy(),
            'final_state': self._state.copy(),
            '_final_obs': done.copy(),
            'episode': {
                'r': self._return.astype(np.float32),
                'l': self._length.copy(),
                'remaining_prr': self._remaining_prr.astype(np.float32),
                'remaining_gt': self._remaining_gt.astype(np.float32),
                'tau': self.episode_tau.astype(np.float32),
                'pattern': self.episode_pattern.copy(),
                'ended_by': ended_by,
            },
            '_episode': done.copy(),
        }

    def __repr__(self):
        return (f'SPRVectorEnv({self.num_envs}, tau_mode={self.tau_mode!r}, tau={self.tau:g}, '
                f'patterns={len(self.patterns)}, seed={self.seed_value})')
