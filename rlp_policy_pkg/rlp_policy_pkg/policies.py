"""The one interface evaluation and policy_node drive a policy through.

    policy = load_policy('servo')                # or 'rl', or a checkpoint path
    policy.reset(n)                              # n envs start episodes
    actions = policy.act(obs, info)              # obs (n, 3, 96, 96) uint8 -> (n, 4) float32

`info` is the env's info dict (vector_env.py) or None (policy_node has only images); a
policy may use info['episode_start'] and info['tau_step'] but never the privileged state.
A policy with `uses_tau_step = True` expects each episode to begin with the blank tau-step
observation of SDC (evaluation then runs the env in tau_mode='policy' with the tau forced).
"""
import importlib.resources
import inspect
import os

import numpy as np

from .servo import Servo, ServoParams


class Policy:
    """Base class: a batch of n envs in, (n, 4) actions (dx, dy, dz, tau) out."""

    name = 'policy'
    uses_tau_step = False

    def reset(self, n):
        """Forget all episode memory; n envs start new episodes."""

    def act(self, obs, info=None):
        raise NotImplementedError


class ServoPolicy(Policy):
    """The training-free visual-servo baseline (servo.py)."""

    name = 'servo'

    def __init__(self, params=ServoParams()):
        self.servo = Servo(params)

    def reset(self, n):
        self.servo.reset(n)

    def act(self, obs, info=None):
        return self.servo.act(obs, info)


class ActorPolicy(Policy):
    """A trained actor (checkpoint.load_actor) behind the Policy interface."""

    def __init__(self, actor, name, deterministic=True, uses_tau_step=False):
        self.actor = actor
        self.name = name
        self.deterministic = deterministic
        self.uses_tau_step = bool(uses_tau_step)
        self._takes_starts = 'starts' in inspect.signature(actor.act).parameters

    def reset(self, n):
        self.actor.reset(n)

    def act(self, obs, info=None):
        kwargs = {'deterministic': self.deterministic}
        if self._takes_starts and info is not None and 'episode_start' in info:
            kwargs['starts'] = info['episode_start']     # clears memory where episodes begin
        actions = self.actor.act(obs, info, **kwargs)
        if hasattr(actions, 'detach'):                      # a torch tensor
            actions = actions.detach().cpu().numpy()
        return np.asarray(actions, np.float32).reshape(len(obs), 4)


SHIPPED_MODEL = ('models', 'policy.pt')      # package data, once a trained model ships


def default_model_path():
    """The model shipped in the package data (rlp_policy_pkg/models/policy.pt), or None."""
    path = importlib.resources.files('rlp_policy_pkg').joinpath(*SHIPPED_MODEL)
    return os.fspath(path) if path.is_file() else None


def policy_from_parameters(policy, model, device, deterministic):
    """policy_node's policy for its parameters; ValueError (one line) for a bad value or a
    model that is missing or does not load."""
    if policy not in ('rl', 'servo'):
        raise ValueError(f"policy must be 'rl' or 'servo', got {policy!r}")
    if device not in ('cpu', 'cuda') and not str(device).startswith('cuda:'):
        raise ValueError(f"device must be 'cpu' or 'cuda', got {device!r}")
    if policy == 'rl':
        import torch
        torch.set_num_threads(1)   # batch-1 inference: a second thread only adds jitter
    return load_policy('servo' if policy == 'servo' else (model or 'rl'), device, bool(deterministic))


def load_policy(name_or_path, device='cpu', deterministic=True):
    """'servo' -> ServoPolicy; 'rl' -> the shipped model; a path -> that checkpoint.

    Raises ValueError with a one-line reason when the model is missing or cannot be loaded.
    """
    if name_or_path == 'servo':
        return ServoPolicy()
    path = default_model_path() if name_or_path == 'rl' else os.fspath(name_or_path)
    if path is None:
        raise ValueError("policy 'rl': no shipped model yet; give a checkpoint path")
    if not os.path.isfile(path):
        raise ValueError(f'model not found: {path}')
    try:
        from .checkpoint import load_actor           # imported late: it needs torch
    except ImportError as e:
        raise ValueError(f'cannot load {path}: {e}') from None
    try:
        actor = load_actor(path, device)
        uses_tau_step = getattr(actor, 'uses_tau_step', None)
        if uses_tau_step is None:          # SDC-trained actors expect the tau step first
            from .checkpoint import load
            uses_tau_step = getattr(load(path)['config'], 'curriculum', None) == 'sdc'
    except Exception as e:          # any loader failure becomes the one-line start-up error
        message = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ValueError(f'cannot load model {path}: {message}') from None
    return ActorPolicy(actor, policy_name(name_or_path), deterministic, uses_tau_step)


def policy_name(name_or_path):
    """The name load_policy gives a policy: 'servo', 'rl', or the checkpoint file's stem."""
    if name_or_path in ('servo', 'rl'):
        return name_or_path
    return os.path.splitext(os.path.basename(os.fspath(name_or_path)))[0]
