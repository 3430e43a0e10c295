"""Every training hyperparameter in one dataclass; `recipe('paper')` is the paper's setup.

The paper (section IV-A) fixes M, T, the learning rates, the minibatch, the epochs, gamma and
the entropy weight; eq. 10 fixes c1 and c2; eqs. 12-13 fix beta. Everything else here is our
choice where the paper is silent, marked "ours".
"""
import dataclasses
from typing import Optional

from rlp_description.episodes import EPISODE_FRAMES
from rlp_perception_pkg.reward import REWARD_TERMS

NETWORKS = ('fc', 'lstm', 'lstm2', 'lstm3')
ENCODERS = ('conv', 'keypoints')
CURRICULA = ('eie', 'ere', 'lic', 'sdc')
REWARDS = tuple(REWARD_TERMS)                    # 'pr_cb_ms' (paper), 'pr_cb', 'pr'


@dataclasses.dataclass
class Config:
    # --- network (networks.py) ---
    network: str = 'lstm'          # 'lstm' (paper), 'fc', 'lstm2', 'lstm3': the ablation of Fig. 15
    encoder: str = 'conv'          # 'conv': the paper's Actor-CNN (4608 features); 'keypoints'
                                   # (ours): spatial-softmax keypoints, networks.KeypointCNN
    keypoints: int = 32            # ours: K of the 'keypoints' encoder
    laser_crop: int = 0            # ours, optional: side (px) of a window of I_reduce centred on
                                   # the laser dot, read by a small CNN beside the encoder
                                   # (networks.LaserCrop); 0 = off (paper)
    hidden: int = 64               # ours: LSTM / FC width of actor and critic (paper silent);
                                   # 128 costs 1.4x the update time on CPU (bench/train_throughput.py)
    init_log_std: float = 0.0      # ours: learned state-independent log sigma, sigma = 1 at start
    noise_correlation: float = 0.0  # ours, optional: rho of AR(1) exploration noise on the position
                                   # deltas (networks.Agent.exploration); 0 = white noise (paper)
    tau_init: float = 0.5          # ours: the randomization level SDC's tau head starts at (the
                                   # mean's bias is logit(tau_init)); 0.5 = a zero bias
    critic: str = 'q'              # 'q': Q(o, s, a) as in the paper; 'v': V(o, s) (no action input)
    precision: str = 'auto'        # ours: 'bf16' runs the encoder and the cores' input projections
                                   # in bfloat16 (networks.py), 'fp32' all in float32; 'auto' = bf16
                                   # where the hardware has it (AMX / AVX512-BF16 / CUDA)

    reward: str = 'pr_cb_ms'      # the SPR reward's terms (eq. 22); 'pr_cb' or 'pr' for the
                                   # ablation of Fig. 16 (rlp_perception_pkg.reward.REWARD_TERMS)
    sdc_gain: float = 20.0         # SDC's r_p factor 1 - exp(-sdc_gain tau) (eq. 24: 20, under
                                   # which any tau above ~0.2 earns nearly all of r_p); ours to
                                   # lower: a smaller gain pays more for harder scenes

    # --- PPO, eqs. 7-10 ---
    total_frames: int = 10_000_000  # T
    rollout_frames: int = 4096     # M, all workers together (each collects M / N)
    minibatch_frames: int = 256    # minibatch size in frames (= minibatch_frames / seq_len sequences)
    epochs: int = 5
    seq_len: int = 32              # ours: training sequences are chunks of this many frames
    gamma: float = 0.99
    gae_lambda: float = 0.95       # ours: GAE lambda (paper uses GAE, gives no lambda)
    clip_eps: float = 0.2          # ours: PPO's usual epsilon (paper gives none)
    c1: float = 1.0                # weight of the squared Bellman error L^QF
    c2: float = 0.01               # weight of the entropy bonus S
    target_kl: float = 0.0         # ours, optional: the actor stops for the rest of an update once
                                   # a minibatch's KL to the rollout policy passes this (the critic
                                   # keeps its epochs); 0 = off (paper: fixed epochs)
    actor_lr: float = 5e-5         # CNN, actor core, mean head and log sigma
    encoder_lr: Optional[float] = None  # ours, optional: the CNN's own rate (None: actor_lr), e.g.
                                   # a slow encoder the critic trains beside a faster actor core
    actor_frozen_frames: int = 0   # ours: the actor is not updated for this many frames, so a fresh
                                   # critic learns the values of an --init actor before it steers it
    critic_lr: float = 1e-3        # critic core and Q head
    adam_eps: float = 1e-5         # ours
    max_grad_norm: float = 0.5     # ours: per optimizer; 0 disables
    norm_adv: bool = True          # ours: advantages normalized per minibatch
    baseline: str = 'mean_action'  # ours: the advantage's baseline V(s) = Q(s, mu(s)) ('q' critic);
                                   # 'taken_action': GAE over Q of the taken actions, zero in
                                   # expectation (ppo.py); measured in results/README
    q_target: str = 'td0'          # 'td0': r + gamma Q(s', a') of eq. 9; 'lambda': GAE return A + Q
    value_norm: bool = False       # ours, optional: the critic learns Q in units of running target
                                   # statistics (networks.Agent.update_value_stats, PopArt), so its
                                   # head need not grow to returns of tens; measured in results/README
    bootstrap_truncated: bool = True  # ours: a time-limit end bootstraps from Q(final obs)

    critic_trains_encoder: bool = False  # ours, optional: the critic's loss also trains the encoder,
                                   # at the actor's rate (eq. 10's sum through the one Actor-CNN);
                                   # False: the critic reads detached features (networks.py)
    input_norm: bool = False       # ours, optional: the cores' inputs (encoder features, the critic's state)
                                   # standardized by running statistics (networks.FeatureNorm)
    aux_coef: float = 0.0          # ours, optional: weight of an auxiliary loss on the encoder's
                                   # features predicting PRR's laser centroid and the remaining
                                   # pattern pixel nearest it (networks.Agent.aux_head); 0 = paper
    critic_next_pixel: bool = False  # ours, optional: the critic's privileged state also holds PRR's
                                   # laser centroid and the remaining pattern pixel nearest it
                                   # (rollout.aux_targets; the actor never sees them)
    dpg_coef: float = 0.0          # ours, optional: weight of a deterministic policy gradient beside
                                   # PPO's: the mean position action moves up the Q critic's dQ/da
                                   # (ppo.deterministic_pg_loss); 0 = paper

    # --- distributed, eqs. 12-13 ---
    beta: float = 0.05             # workers: w <- beta * w_own + (1 - beta) * w_root

    # --- run ---
    curriculum: str = 'sdc'
    envs_per_worker: int = 32      # ours: inference on 32 frames at once costs less a frame than
                                   # on 8 (bench/train_throughput.py); earlier runs used 8 and
                                   # resume with it (their checkpoints hold their config)
    seed: int = 0
    ckpt_every: int = 10           # iterations between checkpoints (and episode restarts, see trainer.py)
    max_steps: int = EPISODE_FRAMES  # frames an episode

    def check_sizes(self):
        """Bounds on what the config allocates: a checkpoint's config is checked before a
        network is built from it (a hostile hidden = 10**7 would ask for ~15 GB)."""
        for name, (lo, hi) in SIZE_BOUNDS.items():
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
                raise ValueError(f'{name} must be an integer in [{lo}, {hi}], got {value!r}')
        return self

    def validate(self, workers=1):
        self.check_sizes()
        if self.network not in NETWORKS:
            raise ValueError(f'network must be one of {NETWORKS}, got {self.network!r}')
        if self.encoder not in ENCODERS:
            raise ValueError(f'encoder must be one of {ENCODERS}, got {self.encoder!r}')
        if self.keypoints < 1:
            raise ValueError(f'keypoints must be >= 1, got {self.keypoints}')
        if self.laser_crop and self.laser_crop % 4:
            raise ValueError(f'laser_crop must be 0 (off) or a multiple of 4, got {self.laser_crop}')
        if self.curriculum not in CURRICULA:
            raise ValueError(f'curriculum must be one of {CURRICULA}, got {self.curriculum!r}')
        if not self.aux_coef >= 0:
            raise ValueError(f'aux_coef must be >= 0, got {self.aux_coef!r}')
        if not self.target_kl >= 0:
            raise ValueError(f'target_kl must be >= 0 (0: off), got {self.target_kl!r}')
        if not self.dpg_coef >= 0:
            raise ValueError(f'dpg_coef must be >= 0, got {self.dpg_coef!r}')
        if self.dpg_coef > 0 and self.critic != 'q':
            raise ValueError("dpg_coef > 0 needs the Q critic (critic='q'): a V critic has no dQ/da")
        if not 0.0 < self.tau_init < 1.0:
            raise ValueError(f'tau_init must be in (0, 1), got {self.tau_init!r}')
        if self.encoder_lr is not None and not self.encoder_lr > 0:
            raise ValueError(f'encoder_lr must be > 0 (or None: actor_lr), got {self.encoder_lr!r}')
        if not 0.0 <= self.noise_correlation < 1.0:
            raise ValueError(f'noise_correlation must be in [0, 1), got {self.noise_correlation!r}')
        if not 0.0 <= self.gae_lambda <= 1.0:
            raise ValueError(f'gae_lambda must be in [0, 1], got {self.gae_lambda!r}')
        if not self.sdc_gain > 0:
            raise ValueError(f'sdc_gain must be > 0, got {self.sdc_gain!r}')
        if self.reward not in REWARDS:
            raise ValueError(f'reward must be one of {REWARDS}, got {self.reward!r}')
        if self.critic not in ('q', 'v'):
            raise ValueError(f"critic must be 'q' or 'v', got {self.critic!r}")
        if self.precision not in ('fp32', 'bf16', 'auto'):
            raise ValueError(f"precision must be 'fp32', 'bf16' or 'auto', got {self.precision!r}")
        if self.baseline not in ('mean_action', 'taken_action'):
            raise ValueError(f"baseline must be 'mean_action' or 'taken_action', got {self.baseline!r}")
        if self.q_target not in ('td0', 'lambda'):
            raise ValueError(f"q_target must be 'td0' or 'lambda', got {self.q_target!r}")
        per_env, rest = divmod(self.rollout_frames, workers * self.envs_per_worker)
        if rest or per_env % self.seq_len:
            raise ValueError(
                f'rollout_frames {self.rollout_frames} must split into {workers} workers x '
                f'{self.envs_per_worker} envs x a multiple of seq_len {self.seq_len}')
        if self.minibatch_frames % self.seq_len or self.rollout_frames % self.minibatch_frames:
            raise ValueError(f'minibatch_frames {self.minibatch_frames} must be a multiple of '
                             f'seq_len {self.seq_len} and divide rollout_frames')
        return self

    def steps_per_env(self, workers=1):
        return self.rollout_frames // (workers * self.envs_per_worker)

    def to_dict(self):
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d):
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f'unknown config keys {sorted(unknown)}')
        # A field a saved config lacks predates it: it takes the value that run trained with.
        return cls(**{**LEGACY, **d})


SIZE_BOUNDS = {'hidden': (1, 2048), 'keypoints': (1, 512), 'laser_crop': (0, 96), 'seq_len': (1, 4096),
               'rollout_frames': (1, 1 << 22), 'minibatch_frames': (1, 1 << 20),
               'epochs': (1, 1000), 'envs_per_worker': (1, 1024), 'max_steps': (1, 1 << 20),
               'ckpt_every': (1, 1 << 20)}

# What runs saved before a field existed trained with.
LEGACY = {'precision': 'fp32', 'value_norm': False, 'baseline': 'taken_action', 'reward': 'pr_cb_ms',
          'aux_coef': 0.0, 'tau_init': 0.5, 'input_norm': False,
          'critic_trains_encoder': False, 'encoder_lr': None, 'noise_correlation': 0.0,
          'dpg_coef': 0.0, 'critic_next_pixel': False, 'laser_crop': 0,
          'target_kl': 0.0, 'sdc_gain': 20.0}


RECIPES = {
    'paper': Config,
    # ours: the paper's PPO with the shipped actor's shape (spatial-softmax keypoints, width
    # 128), e.g. for `train --recipe keypoints --init <imitation policy.pt>`
    'keypoints': lambda: Config(encoder='keypoints', hidden=128),
}


def recipe(name, **overrides):
    """The named configuration with `overrides` applied (keyword = Config field)."""
    if name not in RECIPES:
        raise ValueError(f'recipe must be one of {sorted(RECIPES)}, got {name!r}')
    return dataclasses.replace(RECIPES[name](), **overrides)
