"""Checkpoints: written atomically, read with torch.load(weights_only=True), validated.

Two kinds share one format:
  'train'   everything `train --resume` needs: config, networks, both optimizers, counters,
            curriculum state, and per worker its RNG states (and, for workers other than the
            root, their own soft-updated parameters)
  'policy'  the actor alone plus the config that builds it (`export_policy`), for shipping

`load_actor(path)` reads either and returns a `Policy` for evaluation and policy_node.
"""
import os

import numpy as np
import torch

from .config import Config
from .networks import Agent, LaserCrop

FORMAT = 'rlp-policy-checkpoint'
VERSION = 1
ACTOR_PREFIXES = ('cnn.', 'feature_norm.', 'actor_core.', 'mu_head.', 'log_std')


class CheckpointError(Exception):
    """A checkpoint that cannot be read or does not fit: the message is one line."""


def save(path, payload):
    """torch.save to a temporary file beside `path`, then os.replace: never half a file."""
    path = os.fspath(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = f'{path}.tmp-{os.getpid()}'
    try:
        with open(tmp, 'wb') as f:
            torch.save(payload, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def load(path, kind=None):
    """-> the validated payload dict; CheckpointError (one line) for anything wrong."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise CheckpointError(f'checkpoint {path}: no such file')
    try:
        ckpt = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as exc:   # truncated, not a torch file, or unsafe content
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CheckpointError(f'checkpoint {path} is corrupt or unreadable: {reason[:200]}') from None
    if not isinstance(ckpt, dict) or ckpt.get('format') != FORMAT:
        raise CheckpointError(f'checkpoint {path} is not an rlp_policy_pkg checkpoint')
    if ckpt.get('version') != VERSION:
        raise CheckpointError(f"checkpoint {path} has version {ckpt.get('version')}, "
                              f'this code reads version {VERSION}')
    if kind is not None and ckpt.get('kind') != kind:
        raise CheckpointError(f"checkpoint {path} is a {ckpt.get('kind')!r} checkpoint, "
                              f'expected {kind!r}')
    required = {'train': ('config', 'model', 'optim_actor', 'optim_critic', 'counters',
                          'curriculum', 'workers'),
                'policy': ('config', 'model')}.get(ckpt.get('kind'))
    if required is None:
        raise CheckpointError(f"checkpoint {path} has unknown kind {ckpt.get('kind')!r}")
    missing = [k for k in required if k not in ckpt]
    if missing:
        raise CheckpointError(f'checkpoint {path} lacks {", ".join(missing)}')
    try:
        ckpt['config'] = Config.from_dict(ckpt['config']).check_sizes()
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f'checkpoint {path} has a bad config: {exc}') from None
    return ckpt


def check_state_dict(path, model_sd, expected_sd, only=None):
    """Keys and shapes of `model_sd` match `expected_sd` (restricted to keys starting `only`)."""
    keys = [k for k in expected_sd if only is None or k.startswith(only)]
    missing = [k for k in keys if k not in model_sd]
    if missing:
        raise CheckpointError(f'checkpoint {path} does not match the network: missing {missing[0]}'
                              + (f' and {len(missing) - 1} more' if len(missing) > 1 else ''))
    if only is None:
        extra = [k for k in model_sd if k not in expected_sd]
        if extra:
            raise CheckpointError(f'checkpoint {path} does not match the network: '
                                  f'unexpected {extra[0]}')
    for k in keys:
        got, want = tuple(model_sd[k].shape), tuple(expected_sd[k].shape)
        if got != want:
            raise CheckpointError(f'checkpoint {path} does not match the network: {k} has shape '
                                  f'{got}, expected {want}')
        if model_sd[k].is_floating_point() and not torch.isfinite(model_sd[k]).all():
            # NaN weights give NaN actions: refuse them here (policy_node also guards its output).
            raise CheckpointError(f'checkpoint {path} has non-finite values in {k}')


def rng_state():
    return {'torch': torch.get_rng_state(),
            'cuda': torch.cuda.get_rng_state_all() if torch.cuda.is_initialized() else None}


def set_rng_state(state):
    torch.set_rng_state(state['torch'])
    if state.get('cuda') is not None and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state['cuda'])


def export_policy(train_path, out_path):
    """Writes the actor of a training checkpoint as a small 'policy' checkpoint."""
    ckpt = load(train_path, kind='train')
    actor = {k: v for k, v in ckpt['model'].items() if k.startswith(ACTOR_PREFIXES)}
    save(out_path, {'format': FORMAT, 'version': VERSION, 'kind': 'policy',
                    'config': ckpt['config'].to_dict(), 'model': actor,
                    'counters': ckpt['counters']})


class Policy:
    """The actor of a checkpoint, stepping n environments and keeping its LSTM state."""

    def __init__(self, agent, device='cpu'):
        self.agent, self.device = agent.to(device).eval(), torch.device(device)
        self.n, self.state, self.starts = 0, None, None
        self.reset(1)

    def reset(self, n=1):
        """Forget everything: the next act() starts n new episodes."""
        self.n = int(n)
        self.state = self.agent.actor_core.initial_state(self.n, self.device)
        self.starts = torch.ones(self.n, dtype=torch.bool, device=self.device)

    @torch.inference_mode()
    def act(self, obs, info=None, deterministic=True, starts=None):
        """obs uint8 (n, 3, 96, 96) -> raw actions (n, 4) float32 (dx, dy, dz, tau logit).

        `starts` (n,) bool, optional: envs whose obs begins a new episode (e.g. done flags from
        an autoresetting vector env); their memory is cleared first.
        """
        obs = np.asarray(obs)
        if not obs.flags.writeable:          # e.g. a ROS message's buffer; torch wants its own
            obs = obs.copy()
        obs = torch.as_tensor(obs, device=self.device)
        if obs.ndim == 3:
            obs = obs[None]
        if obs.shape[0] != self.n:
            raise ValueError(f'act: expected {self.n} observations, got {obs.shape[0]} (call reset(n))')
        begin = self.starts
        if starts is not None:
            begin = begin | torch.as_tensor(np.asarray(starts, bool), device=self.device)
        _, mu, self.state = self.agent.actor(obs[None], begin[None], self.state)
        mu = mu[0]
        action = mu if deterministic else mu + torch.exp(self.agent.log_std) * torch.randn_like(mu)
        self.starts = torch.zeros_like(self.starts)
        return action.float().cpu().numpy()


def load_actor(path, device='cpu'):
    """A `Policy` from a 'train' or 'policy' checkpoint; CheckpointError if it does not fit."""
    ckpt = load(path)
    try:
        agent = Agent(ckpt['config'])
    except ValueError as exc:
        raise CheckpointError(f'checkpoint {path} has a bad config: {exc}') from None
    load_actor_into(agent, path, ckpt)
    return Policy(agent, device)


def load_actor_into(agent, path, ckpt=None):
    """Loads the actor of checkpoint `path` into `agent` (its actor's shape, Config's
    ACTOR_FIELDS, must be the checkpoint's), or widens a checkpoint without the laser crop
    into an agent with one: the encoder becomes the crop module's `base`, the core's input
    layer gets zero weights for the crop's features, so the widened actor acts exactly as the
    checkpoint's until training moves those weights. CheckpointError if neither fits. `ckpt`:
    the checkpoint already read with load(path), so it is not read twice."""
    ckpt = load(path) if ckpt is None else ckpt
    saved, model = ckpt['config'], ckpt['model']
    if saved.laser_crop == 0 and isinstance(agent.cnn, LaserCrop):
        if saved.input_norm:
            raise CheckpointError(f'checkpoint {path}: an actor with input_norm cannot be widened '
                                  'with the laser crop (its feature statistics have no crop part)')
        model = {('cnn.base.' + k[4:] if k.startswith('cnn.') else k): v for k, v in model.items()}
        layer = next(k for k, p in agent.named_parameters() if p is agent.actor_core.input_layer.weight)
        old = model.get(layer)
        new = agent.state_dict()[layer]
        if old is not None and old.shape[0] == new.shape[0] and old.shape[1] < new.shape[1]:
            model[layer] = torch.cat([old, old.new_zeros(old.shape[0], new.shape[1] - old.shape[1])], 1)
        fresh = {k: v for k, v in agent.state_dict().items()
                 if k.startswith('cnn.') and not k.startswith('cnn.base.')}
        model.update(fresh)                       # the crop's CNN: its own initialization
    check_state_dict(path, model, agent.state_dict(), only=ACTOR_PREFIXES)
    agent.load_state_dict({k: v for k, v in model.items() if k.startswith(ACTOR_PREFIXES)},
                          strict=False)
    return ckpt
