"""The actor-critic of docs/design.md section 6 (paper Fig. 5).

    Actor-CNN    I_reduce uint8 (3, 96, 96) -> 32 x 12 x 12 = 4608 features (encoder 'conv', the
                 paper's), or K keypoints (x, y, mean activation) = 3K features (encoder
                 'keypoints', ours: see KeypointCNN)
                 Optionally (ours, Config.laser_crop) a window centred on the laser dot
                 beside it (see LaserCrop)
    Actor core   features -> LSTM (or FC / stacked LSTM, the Fig. 15 ablation) -> mean mu (4,)
    policy       N(mu, diag(sigma^2)) over a = (dx, dy, dz, tau); log sigma is a learned,
                 state-independent parameter; at test time a = mu
    Critic core  [features, a, s] (4608 + 4 + 25 = 4637) -> LSTM -> Q(o, s, a)

The critic reads the actor's features *detached*: the critic learns 20x faster (lr 1e-3 vs 5e-5)
and would otherwise reshape the CNN at the critic's rate; detached, the two optimizers own
disjoint parameters, so eq. 10's sum splits exactly into an actor and a critic step.
Config.critic_trains_encoder (ours, optional) lets the critic's loss reach the CNN, applied at
the actor's (or Config.encoder_lr's) rate: the encoder then learns what the value needs too.

Recurrent cores take `starts` (T, B) bool: where True, the state is zeroed before that frame,
so one sequence may span several episodes and a rollout step (T = 1) and a training sequence
(T = seq_len) compute the same numbers.

Precision (ours): `Agent.set_precision('bf16')` runs the heavy parts, the encoder and the
cores' input projections (4608 -> 4H, 4637 -> 4H: most of the FLOPs), in bfloat16 under
autocast, which CPUs with AMX or AVX512-BF16 (and CUDA cards) run several times faster; the
recurrences, heads, log-probabilities and Q stay float32. Training uses it for rollouts and
updates alike, so both compute the same numbers; inference (Policy) stays float32.
"""
import contextlib
import math

import numpy as np
import torch
from torch import nn

from rlp_perception_pkg.prr import PRRParams
from rlp_sim_pkg.state import STATE_DIM

from .config import ENCODERS, Config

OBS_SHAPE = (3, 96, 96)
FEATURES = 32 * 12 * 12          # the paper's encoder
ACTION_DIM = 4
NEXT_PIXEL_DIM = 4              # laser and next pattern pixel, (x, y) each (rollout.aux_targets)
# Which action components a step's log-probability uses: positions (dx, dy, dz) on ordinary
# frames, tau alone on the SDC tau step (docs/design.md section 6).
POSITION_MASK = (1.0, 1.0, 1.0, 0.0)
TAU_MASK = (0.0, 0.0, 0.0, 1.0)
LAYERS = {'fc': 0, 'lstm': 1, 'lstm2': 2, 'lstm3': 3}


PRECISIONS = ('fp32', 'bf16', 'auto')


def bf16_is_fast(device='cpu'):
    """True where bfloat16 matmuls and convolutions have hardware support."""
    device = torch.device(device)
    if device.type == 'cuda':
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    try:
        flags = open('/proc/cpuinfo').read()
    except OSError:
        return False
    return ' amx_bf16' in flags or ' avx512_bf16' in flags


def resolve_precision(precision, device='cpu'):
    """'auto' -> 'bf16' where it is fast, else 'fp32'."""
    if precision not in PRECISIONS:
        raise ValueError(f'precision must be one of {PRECISIONS}, got {precision!r}')
    if precision == 'auto':
        return 'bf16' if bf16_is_fast(device) else 'fp32'
    return precision


def low_precision(module, x):
    """autocast to bfloat16 while `module.bf16` is set (a no-op otherwise)."""
    if not getattr(module, 'bf16', False):
        return contextlib.nullcontext()
    return torch.autocast(device_type=x.device.type, dtype=torch.bfloat16)


def layer_init(layer, gain=math.sqrt(2.0), bias=0.0):
    nn.init.orthogonal_(layer.weight, gain)
    if layer.bias is not None:
        nn.init.constant_(layer.bias, bias)
    return layer


class ActorCNN(nn.Module):
    """(B, 3, 96, 96) uint8 -> (B, 4608): 8x8/4 -> 16x24x24, 4x4/2 -> 32x12x12, ReLU."""

    def __init__(self):
        super().__init__()
        self.net = nn.Sequential(
            layer_init(nn.Conv2d(3, 16, 8, stride=4, padding=2)), nn.ReLU(),
            layer_init(nn.Conv2d(16, 32, 4, stride=2, padding=1)), nn.ReLU(),
            nn.Flatten())

    def forward(self, obs):
        # conv(x / 255) with the 1/255 folded into the first kernel: one pass less over the pixels
        conv1 = self.net[0]
        x = nn.functional.conv2d(_pixels(obs), conv1.weight * (1.0 / 255.0), conv1.bias, stride=4, padding=2)
        return self.net[2:](self.net[1](x))


def _pixels(obs):
    """uint8 pixels as the convolution's input type: bfloat16 under autocast (0..255 are exact
    in bfloat16), saving a float32 copy of every image, else float32."""
    if torch.is_autocast_enabled(obs.device.type):
        return obs.to(torch.get_autocast_dtype(obs.device.type))
    return obs.float()


class KeypointCNN(nn.Module):
    """(B, 3, 96, 96) uint8 -> (B, 3K): K spatial-softmax keypoints (ours, not the paper's).

    The paper's first convolution (8x8/4 -> 16 x 24 x 24), a 3x3 convolution (32 channels,
    receptive field 16 px: the dot and the stroke around it), a 1x1 convolution to K maps, and
    per map the softmax-weighted mean position (x, y) and the map's mean activation. On a
    96 px image whose board is ~30 px wide the flattened 12 x 12 grid of the paper locates the
    dot to a cell of 8 px; the expectation over a 24 x 24 softmax is sub-pixel, and what the
    action needs is the direction from the dot to the stroke ahead, a difference of positions.
    Positions are in units of 8 px from the image centre (range +-6), so a pixel is 0.125.
    """

    GRID = 24

    def __init__(self, keypoints=32):
        super().__init__()
        self.keypoints = keypoints
        self.conv1 = layer_init(nn.Conv2d(3, 16, 8, stride=4, padding=2))
        self.conv2 = layer_init(nn.Conv2d(16, 32, 3, padding=1))
        self.maps = layer_init(nn.Conv2d(32, keypoints, 1), 1.0)
        centres = (torch.arange(self.GRID, dtype=torch.float32) + 0.5) * (96 / self.GRID) - 48.0
        self.register_buffer('pos', centres / 8.0, persistent=False)

    @property
    def features(self):
        return 3 * self.keypoints

    def forward(self, obs):
        x = nn.functional.conv2d(_pixels(obs), self.conv1.weight * (1.0 / 255.0), self.conv1.bias,
                                 stride=4, padding=2)
        m = self.maps(torch.relu(self.conv2(torch.relu(x))))        # (B, K, 24, 24)
        b, k = m.shape[:2]
        p = torch.softmax(m.reshape(b, k, -1), -1).reshape(b, k, self.GRID, self.GRID)
        x_mean = (p.sum(2) * self.pos).sum(-1)                       # (B, K)
        y_mean = (p.sum(3) * self.pos).sum(-1)
        return torch.cat([x_mean, y_mean, m.mean((2, 3))], -1)


def make_encoder(encoder, keypoints, laser_crop=0):
    """-> (module, its feature count)."""
    if encoder == 'conv':
        cnn, features = ActorCNN(), FEATURES
    elif encoder == 'keypoints':
        cnn = KeypointCNN(keypoints)
        features = cnn.features
    else:
        raise ValueError(f'encoder must be one of {ENCODERS}, got {encoder!r}')
    if laser_crop:
        if laser_crop % 4 or not 0 < laser_crop <= 96:
            raise ValueError(f'laser_crop must be 0 (off) or a multiple of 4 up to 96, got {laser_crop!r}')
        cnn = LaserCrop(cnn, features, laser_crop)
        features = cnn.features
    return cnn, features


LASER_VALUE_MIN = 200     # the dot is brighter red than any background the simulator draws
BOARD_REACH = 2           # px: how far from a board pixel a dot pixel may be
PRR = PRRParams()         # PRR's thresholds, which the dot's pixels must pass as well


def _red(px):
    """PRR's laser colour rule (prr.laser_mask: |hue - red| <= laser_hue_halfwidth OpenCV
    units, saturation >= laser_sat_min) on (..., 3) int32 RGB, for bright pixels (max channel
    >= LASER_VALUE_MIN). With red the largest channel, hue = 60 (g - b) / (hi - lo) degrees,
    and an OpenCV unit is 2 degrees. `px`: a torch tensor or a numpy array."""
    xp = np if isinstance(px, np.ndarray) else torch
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    hi, lo = xp.amax(px, -1), xp.amin(px, -1)
    return ((r >= hi) & (abs(g - b) * 30 <= PRR.laser_hue_halfwidth * (hi - lo))
            & ((hi - lo) * 255 >= PRR.laser_sat_min * hi) & (hi >= LASER_VALUE_MIN))


def _board(px):
    """PRR's plane threshold (gray >= plane_gray_min, saturation <= plane_sat_max) on (..., 3)
    int32 RGB, a torch tensor or a numpy array."""
    xp = np if isinstance(px, np.ndarray) else torch
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    hi, lo = xp.amax(px, -1), xp.amin(px, -1)
    return ((299 * r + 587 * g + 114 * b >= 1000 * PRR.plane_gray_min)
            & ((hi - lo) * 255 <= PRR.plane_sat_max * hi))


def locate_laser(obs):
    """(B, 3, H, W) uint8 I_reduce -> centroid (B, 2) float (x, y) in pixels, seen (B,) bool.

    The dot's pixels: PRR's laser colour rule, bright (max channel >= LASER_VALUE_MIN) and
    within BOARD_REACH px of a board pixel, which stands in for PRR's plane mask (red
    background pixels are neither). Where none is found the centroid is the image centre.
    Fixed image processing without parameters: the same numbers in rollouts, updates and
    policy_node. It looks only at the few pixels that can pass (red >= LASER_VALUE_MIN and the
    smaller of green and blue <= 255 - laser_sat_min, which the saturation rule implies).
    On the CPU it runs in numpy, whose small-array operations cost a fraction of torch's
    (a frame has a handful of candidates, and policy_node calls this once a frame); the torch
    form, for CUDA tensors, computes the same numbers (tests/test_policy_networks.py).
    """
    if obs.device.type == 'cpu':
        centre, seen = _locate_laser_numpy(obs.numpy())
        return torch.from_numpy(centre), torch.from_numpy(seen)
    return _locate_laser_torch(obs)


def _candidates(obs):
    """The pixels (B, H, W) that can pass: red >= LASER_VALUE_MIN, min(green, blue) <= 255 - laser_sat_min."""
    minimum = np.minimum if isinstance(obs, np.ndarray) else torch.minimum
    return (obs[:, 0] >= LASER_VALUE_MIN) & (minimum(obs[:, 1], obs[:, 2]) <= 255 - PRR.laser_sat_min)


def _locate_laser_numpy(obs):
    count, _, height, width = obs.shape
    n, y, x = np.nonzero(_candidates(obs))
    keep = _red(obs[n, :, y, x].astype(np.int32))
    n, y, x = n[keep], y[keep], x[keep]
    offsets = np.arange(-BOARD_REACH, BOARD_REACH + 1)
    rows = y[:, None, None] + offsets[:, None]                           # (K, 5, 1)
    cols = x[:, None, None] + offsets                                    # (K, 1, 5)
    # clipped to the image: a window past an edge then repeats pixels it holds anyway
    near_px = obs[n[:, None, None], :, rows.clip(0, height - 1), cols.clip(0, width - 1)]
    near = _board(near_px.astype(np.int32)).any((1, 2))
    n, y, x = n[near], y[near], x[near]
    pixels = np.bincount(n, minlength=count).astype(np.float32)
    sums = np.stack([np.bincount(n, x, count), np.bincount(n, y, count)], -1).astype(np.float32)
    seen = pixels > 0
    centre = np.array([(width - 1) / 2, (height - 1) / 2], np.float32)
    return np.where(seen[:, None], sums / np.maximum(pixels, 1)[:, None], centre), seen


def _locate_laser_torch(obs):
    count, height, width = obs.shape[0], obs.shape[2], obs.shape[3]
    n, y, x = _candidates(obs).nonzero(as_tuple=True)
    keep = _red(obs[n, :, y, x].to(torch.int32))
    n, y, x = n[keep], y[keep], x[keep]
    reach = BOARD_REACH
    padded = nn.functional.pad(obs, (reach, reach, reach, reach))        # black: not board
    offsets = torch.arange(2 * reach + 1, device=obs.device)
    rows = (y.unsqueeze(-1) + offsets).repeat_interleave(2 * reach + 1, -1)     # (K, 25)
    cols = (x.unsqueeze(-1) + offsets).repeat(1, 2 * reach + 1)
    near = _board(padded[n.unsqueeze(-1), :, rows, cols].to(torch.int32)).any(-1)
    n, y, x = n[near], y[near], x[near]
    zeros = torch.zeros(count, device=obs.device)
    pixels = zeros.index_add(0, n, torch.ones_like(x, dtype=torch.float32))
    sums = torch.stack([zeros.index_add(0, n, x.float()), zeros.index_add(0, n, y.float())], -1)
    seen = pixels > 0
    centre = torch.tensor([(width - 1) / 2, (height - 1) / 2], device=obs.device)
    return torch.where(seen.unsqueeze(-1), sums / pixels.clamp(min=1).unsqueeze(-1), centre), seen


def crop_at(obs, centre, size, fill=127):
    """(B, C, H, W) -> (B, C, size, size): the windows whose centres are the pixels nearest
    `centre` (B, 2) (x, y); outside the image is `fill`."""
    half = size // 2
    padded = nn.functional.pad(obs, (half, half, half, half), value=fill)
    corner = centre.round().long()                       # the window's corner in `padded`
    span = torch.arange(size, device=obs.device)
    rows = (corner[:, 1:2] + span).unsqueeze(-1)         # (B, size, 1)
    cols = (corner[:, 0:1] + span).unsqueeze(1)          # (B, 1, size)
    batch = torch.arange(obs.shape[0], device=obs.device).view(-1, 1, 1)
    return padded[batch, :, rows, cols].permute(0, 3, 1, 2)


class LaserCrop(nn.Module):
    """An encoder plus a view centred on the laser dot (ours, Config.laser_crop).

    The global encoder places the dot and the stroke on the image, about to 7 px (the
    auxiliary loss's fit, results/README), but a policy that covers new stroke each frame
    must know the stroke's direction from the dot to a pixel. In a window centred on the
    dot that is the same question wherever the dot is. Features: the encoder's, the crop
    CNN's (3x3 convolutions, 32 x size/4 x size/4), and the dot's position (x, y in the
    keypoints' units of 8 px from the centre) with a seen flag.
    """

    def __init__(self, base, base_features, size):
        super().__init__()
        self.base, self.size = base, size
        self.conv1 = layer_init(nn.Conv2d(3, 16, 3, padding=1))
        self.conv = nn.Sequential(
            nn.ReLU(), layer_init(nn.Conv2d(16, 32, 3, stride=2, padding=1)),
            nn.ReLU(), layer_init(nn.Conv2d(32, 32, 3, stride=2, padding=1)),
            nn.ReLU(), nn.Flatten())
        self.features = base_features + 32 * (size // 4) ** 2 + 3

    def forward(self, obs):
        centre, seen = locate_laser(obs)
        crop = crop_at(obs, centre, self.size)
        x = nn.functional.conv2d(_pixels(crop), self.conv1.weight * (1.0 / 255.0), self.conv1.bias,
                                 padding=1)
        local = self.conv(x)
        where = torch.cat([(centre - 47.5) / 8.0, seen.unsqueeze(-1).float()], -1)
        base = self.base(obs)
        return torch.cat([base, local.to(base.dtype), where.to(base.dtype)], -1)


class FeatureNorm(nn.Module):
    """Standardizes each input by running statistics (ours, Config.input_norm).

    On an image that is mostly board and background, the encoder's features are nearly the
    same in every frame: across frames they vary by ~1 % of their mean (the dot is 2-3 px), so
    the cores' inputs are dominated by one constant vector, and Adam, moving each of 4608
    weights by about its rate, moves that direction 4608 times as fast as any informative one
    (a state-independent drift; a critic that fits nothing). The critic's 25-d state varies by
    ~0.1 against weights of ~0.015. Subtracting each input's mean and dividing by its spread
    makes what changes from frame to frame the input. The statistics are buffers, moved by
    `update` after each PPO update, so a rollout and the update after it see the same numbers.
    """

    EPS = 1e-3                    # caps the gain at ~30 for features that never vary

    def __init__(self, features):
        super().__init__()
        self.register_buffer('mean', torch.zeros(features))
        self.register_buffer('var', torch.ones(features))
        self.register_buffer('count', torch.zeros((), dtype=torch.long))

    def forward(self, x):
        return (x - self.mean) * torch.rsqrt(self.var + self.EPS)

    @torch.no_grad()
    def update(self, x, rate):
        """Moves the statistics toward those of `x` (N, F) with weight `rate`; the first call sets them."""
        rate = 1.0 if int(self.count) == 0 else rate
        x = x.float()
        self.mean.mul_(1 - rate).add_(rate * x.mean(0))
        self.var.mul_(1 - rate).add_(rate * x.var(0, unbiased=False))
        self.count.add_(1)


class LSTMCore(nn.Module):
    """`layers` stacked LSTM layers whose state is zeroed where `starts` is True.

    The input projection runs on all T frames at once; only the recurrent part loops.
    state = (h, c), each (layers, B, hidden).
    """

    def __init__(self, inputs, hidden, layers):
        super().__init__()
        self.hidden, self.layers = hidden, layers
        self.ih = nn.ModuleList(layer_init(nn.Linear(inputs if i == 0 else hidden, 4 * hidden), 1.0)
                                for i in range(layers))
        self.hh = nn.ModuleList(layer_init(nn.Linear(hidden, 4 * hidden, bias=False), 1.0)
                                for _ in range(layers))
        for ih in self.ih:                       # forget gate bias 1 (gate order i, f, g, o)
            nn.init.constant_(ih.bias[hidden:2 * hidden], 1.0)

    @property
    def input_layer(self):
        return self.ih[0]

    def initial_state(self, n, device=None):
        z = torch.zeros(self.layers, n, self.hidden, device=device)
        return z, z.clone()

    def forward(self, x, starts, state):
        y, state, _ = self.run_traced(x, starts, state, trace=False)
        return y, state

    def run_traced(self, x, starts, state, trace=True):
        """forward, plus (with trace) what `branch` needs, detached: the first layer's input
        gates and every layer's state each step started from, (T, B, ...) each."""
        keep = (~starts).to(torch.float32).unsqueeze(-1)    # (T, B, 1)
        h_out, c_out, gates0, prevs = [], [], None, []
        for layer in range(self.layers):
            with low_precision(self, x):
                gates_x = self.ih[layer](x).float()        # (T, B, 4H)
            if layer == 0 and trace:
                gates0 = gates_x.detach()
            h, c = state[0][layer], state[1][layer]
            ys, hs, cs = [], [], []
            # unbind, not gates_x[t]: indexing's backward would build a (T, B, 4H) zero tensor per step
            for gx, k in zip(gates_x.unbind(0), keep.unbind(0)):
                h, c = h * k, c * k
                if trace:
                    hs.append(h.detach())
                    cs.append(c.detach())
                i, f, g, o = (gx + self.hh[layer](h)).chunk(4, -1)
                c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
                h = torch.sigmoid(o) * torch.tanh(c)
                ys.append(h)
            if trace:
                prevs.append((torch.stack(hs), torch.stack(cs)))
            x = torch.stack(ys)
            h_out.append(h)
            c_out.append(c)
        return x, (torch.stack(h_out), torch.stack(c_out)), (gates0, prevs)

    def branch(self, trace, delta):
        """The top layer's output at every step had the first layer's input gates been
        gates0 + delta, each step from the state it started from (all steps at once)."""
        gates0, prevs = trace
        x = None
        for layer, (h, c) in enumerate(prevs):
            gx = gates0 + delta if layer == 0 else self.ih[layer](x)
            i, f, g, o = (gx + self.hh[layer](h)).chunk(4, -1)
            c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
            x = torch.sigmoid(o) * torch.tanh(c)
        return x


class FCCore(nn.Module):
    """The ablation's fully connected core: Linear + ReLU, no memory (a dummy state)."""

    def __init__(self, inputs, hidden):
        super().__init__()
        self.fc = layer_init(nn.Linear(inputs, hidden))

    @property
    def input_layer(self):
        return self.fc

    def initial_state(self, n, device=None):
        z = torch.zeros(1, n, 1, device=device)
        return z, z.clone()

    def forward(self, x, starts, state):
        y, state, _ = self.run_traced(x, starts, state, trace=False)
        return y, state

    def run_traced(self, x, starts, state, trace=True):
        with low_precision(self, x):
            y = self.fc(x).float()
        return torch.relu(y), state, (y.detach() if trace else None)

    def branch(self, trace, delta):
        return torch.relu(trace + delta)


def make_core(network, inputs, hidden):
    if network not in LAYERS:
        raise ValueError(f'network must be one of {tuple(LAYERS)}, got {network!r}')
    return FCCore(inputs, hidden) if network == 'fc' else LSTMCore(inputs, hidden, LAYERS[network])


def masked_log_prob(mu, log_std, action, mask):
    """Sum over the masked components of log N(action; mu, sigma)."""
    z = (action - mu) * torch.exp(-log_std)
    per_dim = -0.5 * z * z - log_std - 0.5 * math.log(2 * math.pi)
    return (per_dim * mask).sum(-1)


def masked_entropy(log_std, mask):
    return ((0.5 + 0.5 * math.log(2 * math.pi) + log_std) * mask).sum(-1)


class Agent(nn.Module):
    """Actor (CNN + core + Gaussian head) and critic (core + Q head), per Config."""

    def __init__(self, cfg: Config = None):
        super().__init__()
        cfg = cfg or Config()
        self.network, self.critic_kind = cfg.network, cfg.critic
        self.noise_correlation = cfg.noise_correlation
        self.critic_trains_encoder = cfg.critic_trains_encoder
        self.cnn, self.features = make_encoder(cfg.encoder, cfg.keypoints, cfg.laser_crop)
        self.actor_core = make_core(cfg.network, self.features, cfg.hidden)
        self.feature_norm = FeatureNorm(self.features) if cfg.input_norm else None
        # the critic's privileged state: the sim's 25 numbers, and optionally where the laser
        # and the nearest remaining pattern pixel are (Config.critic_next_pixel)
        self.state_dim = STATE_DIM + (NEXT_PIXEL_DIM if cfg.critic_next_pixel else 0)
        self.state_norm = FeatureNorm(self.state_dim) if cfg.input_norm else None
        self.mu_head = layer_init(nn.Linear(cfg.hidden, ACTION_DIM), 0.01)
        with torch.no_grad():     # SDC's first episodes are drawn near tau_init (Config)
            self.mu_head.bias[3] = math.log(cfg.tau_init / (1.0 - cfg.tau_init))
        self.log_std = nn.Parameter(torch.full((ACTION_DIM,), float(cfg.init_log_std)))
        critic_in = self.features + self.state_dim + (ACTION_DIM if cfg.critic == 'q' else 0)
        self.critic_core = make_core(cfg.network, critic_in, cfg.hidden)
        self.q_head = layer_init(nn.Linear(cfg.hidden, 1), 1.0)
        if cfg.input_norm:
            # the state and action columns get weights for their own width, not 1/sqrt(4637) ones
            ih = self.critic_core.input_layer.weight
            with torch.no_grad():
                ih[:, self.features:] = nn.init.orthogonal_(torch.empty(ih.shape[0], ih.shape[1] - self.features))
        # Ours, optional (Config.aux_coef): laser and next pattern pixel, (x, y) each in [-1, 1],
        # read linearly off the encoder's features, so the encoder learns where things are.
        self.aux_head = layer_init(nn.Linear(self.features, 4), 0.01) if cfg.aux_coef > 0 else None
        # Value normalization (ours, Config.value_norm): the head predicts Q in units of these
        # running statistics of the critic's targets, so an LSTM critic whose head starts near
        # |Q| <= 1 can follow SPR returns of tens; update_value_stats keeps Q itself unchanged.
        self.register_buffer('value_mean', torch.zeros(()))
        self.register_buffer('value_std', torch.ones(()))
        # Convolution weights channels_last, oneDNN's own layout: activations are not reordered
        # to and from it at every layer. The same numbers; a training minibatch 1.15x (keypoints
        # and window) to 1.2x (the paper's encoder) faster on 2 CPU cores (bench/encoder_layout.py).
        self.cnn.to(memory_format=torch.channels_last)

    def set_precision(self, precision):
        """'fp32' or 'bf16' (or 'auto') for the encoder and the cores' input projections."""
        device = next(self.parameters()).device
        bf16 = resolve_precision(precision, device) == 'bf16'
        for module in (self, self.actor_core, self.critic_core):
            module.bf16 = bf16
        return self

    def actor_parameters(self):
        aux = [*self.aux_head.parameters()] if self.aux_head is not None else []
        return [*self.cnn.parameters(), *self.actor_core.parameters(),
                *self.mu_head.parameters(), self.log_std, *aux]

    def critic_parameters(self):
        return [*self.critic_core.parameters(), *self.q_head.parameters()]

    def initial_state(self, n, device=None):
        """(actor (h, c), critic (h, c)) for n environments, all zeros."""
        return (self.actor_core.initial_state(n, device), self.critic_core.initial_state(n, device))

    # Both take time-major (T, B, ...) inputs.
    def actor(self, obs, starts, state):
        """-> features (T, B, F), mu (T, B, 4), new actor state."""
        t, b = obs.shape[:2]
        with low_precision(self, obs):
            features = self.cnn(obs.reshape(t * b, *obs.shape[2:]))
        features = features.reshape(t, b, self.features)
        if self.feature_norm is not None:
            features = self.feature_norm(features)
        y, state = self.actor_core(features, starts, state)
        return features, self.mu_head(y), state

    @torch.no_grad()
    def fixed_actor(self, obs, action, starts, mask, state, prev_noise=None, chunk=16):
        """evaluate()'s actor half without gradients: features, log-prob and entropy (T, B) of
        training sequences, `chunk` sequences at a time (the encoder's activations of a whole
        rollout would take gigabytes). For an update whose actor has stopped (ppo.update)."""
        parts = []
        for lo in range(0, obs.shape[1], chunk):
            b = slice(lo, lo + chunk)
            features, mu, _ = self.actor(obs[:, b], starts[:, b], tuple(s[:, b] for s in state))
            mean, log_std = self.exploration(mu, None if prev_noise is None else prev_noise[:, b])
            parts.append((features, masked_log_prob(mean, log_std, action[:, b], mask[:, b]),
                          masked_entropy(log_std, mask[:, b])))
        return tuple(torch.cat(p, 1) for p in zip(*parts))

    def critic(self, features, priv, action, starts, state, trace=False):
        """-> Q (T, B), new critic state (and with trace, what q_slope needs). `features`
        are detached here unless the critic trains the encoder (Config.critic_trains_encoder)."""
        dtype = features.dtype              # bfloat16 features: no float32 copy of the input
        if self.state_norm is not None:
            priv = self.state_norm(priv)
        if not self.critic_trains_encoder:
            features = features.detach()
        parts = [features, priv.to(dtype)] + ([action.to(dtype)] if self.critic_kind == 'q' else [])
        y, state, core_trace = self.critic_core.run_traced(torch.cat(parts, -1), starts, state, trace)
        q = self.q_head(y).squeeze(-1) * self.value_std + self.value_mean
        return (q, state, core_trace) if trace else (q, state)

    def q_slope(self, core_trace, action, at):
        """dQ/da at a = `at` (T, B, 4), in the critic's normalized units, each step from the
        recurrent state the taken actions led to (critic(..., trace=True) with `action`).
        Nothing here reaches a parameter's gradient: it is a direction for the actor's mean
        (Config.dpg_coef). The first layer is linear in the action, so Q at another action
        needs only its gates moved, not a second pass over the 4,637-wide input."""
        w_action = self.critic_core.input_layer.weight[:, -ACTION_DIM:].detach().float()
        with torch.enable_grad():
            at = at.detach().requires_grad_(True)
            delta = (at - action.detach()) @ w_action.t()
            q = self.q_head(self.critic_core.branch(core_trace, delta)).squeeze(-1)
            (slope,) = torch.autograd.grad(q.sum(), at)
        return slope

    @torch.no_grad()
    def update_input_stats(self, obs, priv, rate, chunk=512):
        """The FeatureNorms' statistics: the encoder's raw features of `obs` (T, B, 3, 96, 96)
        and the privileged states `priv` (T, B, 25)."""
        flat = obs.reshape(-1, *obs.shape[2:])
        parts = []
        for i in range(0, flat.shape[0], chunk):
            with low_precision(self, flat):
                parts.append(self.cnn(flat[i:i + chunk]).float())
        self.feature_norm.update(torch.cat(parts), rate)
        self.state_norm.update(priv.reshape(-1, priv.shape[-1]), rate)

    @torch.no_grad()
    def update_value_stats(self, targets, rate):
        """Moves the value statistics toward the mean and std of `targets` (weight `rate`) and
        rescales the Q head so that every Q stays what it was (PopArt, van Hasselt et al. 2016)."""
        mean, std = self.value_mean.clone(), self.value_std.clone()
        second = std ** 2 + mean ** 2
        new_mean = (1 - rate) * mean + rate * targets.mean()
        new_second = (1 - rate) * second + rate * (targets ** 2).mean()
        new_std = (new_second - new_mean ** 2).clamp_min(1e-4).sqrt()
        self.q_head.weight.mul_(std / new_std)
        self.q_head.bias.copy_((std * self.q_head.bias + mean - new_mean) / new_std)
        self.value_mean.copy_(new_mean)
        self.value_std.copy_(new_std)

    def exploration(self, mu, prev_noise=None):
        """Mean and log sigma of a step's Gaussian, given the previous step's exploration noise.

        Ours, optional (Config.noise_correlation = rho > 0): the position part of the noise is
        AR(1), eps_t = rho eps_t-1 + sqrt(1 - rho^2) sigma xi_t, so the step's Gaussian is
        N(mu + rho eps_t-1, (1 - rho^2) sigma^2) and sigma stays the noise's marginal std. The
        joints low-pass white noise into a jitter of the dot; correlated noise bends its path
        for several frames, which is what tracing a stroke needs to explore. eps_t-1 is an
        input recorded in the rollout, like the observation. rho = 0 is the paper's white noise.
        """
        rho = self.noise_correlation
        if rho == 0.0:
            return mu, self.log_std
        position = self.log_std.new_tensor(POSITION_MASK)
        if prev_noise is not None:
            mu = mu + rho * prev_noise * position
        return mu, self.log_std + 0.5 * math.log1p(-rho * rho) * position

    @torch.no_grad()
    def step(self, obs, priv, starts, state, mask, deterministic=False, prev_noise=None):
        """One rollout step for B envs: (B, ...) inputs -> action, log-prob, Q, V, new state
        and the action's exploration noise (action - mu; zeros when deterministic).

        V is the advantage's baseline: V(o, s) itself for a 'v' critic; for a 'q' critic,
        Q at the step's mean action from the same recurrent state, V(s) ~ Q(s, mu(s)).
        `prev_noise` (B, 4) is the previous step's noise (see exploration).
        """
        a_state, c_state = state
        features, mu, a_state = self.actor(obs[None], starts[None], a_state)
        mu = mu[0]
        mean, log_std = self.exploration(mu, prev_noise)
        action = mu if deterministic else mean + torch.exp(log_std) * torch.randn_like(mu)
        logp = masked_log_prob(mean, log_std, action, mask)
        q, c_next = self.critic(features, priv[None], action[None], starts[None], c_state)
        v = q
        if self.critic_kind == 'q':
            v, _ = self.critic(features, priv[None], mean[None], starts[None], c_state)
        return action, logp, q[0], v[0], (a_state, c_next), action - mu

    def evaluate(self, obs, priv, action, starts, mask, state, aux=False, prev_noise=None,
                 slope=False):
        """Training sequences (T, B, ...) from initial `state` -> log-prob, entropy, Q (T, B);
        then with aux=True the auxiliary head's predictions (T, B, 4), and with slope=True the
        step's mean (T, B, 4) and dQ/da there (q_slope). `prev_noise` (T, B, 4): each step's
        previous exploration noise, as recorded by the rollout."""
        features, mu, _ = self.actor(obs, starts, state[0])
        mean, log_std = self.exploration(mu, prev_noise)
        logp = masked_log_prob(mean, log_std, action, mask)
        entropy = masked_entropy(log_std, mask)
        if slope:
            q, _, core_trace = self.critic(features, priv, action, starts, state[1], trace=True)
        else:
            q, _ = self.critic(features, priv, action, starts, state[1])
        out = (logp, entropy, q)
        if aux:
            out += (self.aux_head(features.float()),)
        if slope:
            out += (mean, self.q_slope(core_trace, action, mean))
        return out
