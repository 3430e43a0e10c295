"""The actor-critic of docs/design.md section 6: shapes, variants, episode resets, detached
features."""
import math

import pytest
import torch

from rlp_policy_pkg.checkpoint import Policy
from rlp_policy_pkg.config import Config
from rlp_policy_pkg.networks import FEATURES, Agent, masked_log_prob


pytestmark = pytest.mark.usefixtures('one_torch_thread')

T, B = 5, 3


def batch(t=T, b=B, seed=0):
    g = torch.Generator().manual_seed(seed)
    obs = torch.randint(0, 256, (t, b, 3, 96, 96), dtype=torch.uint8, generator=g)
    priv = torch.randn(t, b, 25, generator=g)
    action = torch.randn(t, b, 4, generator=g)
    return obs, priv, action


@pytest.mark.parametrize('network', ['fc', 'lstm', 'lstm2', 'lstm3'])
def test_shapes_of_every_variant(network):
    torch.manual_seed(0)
    agent = Agent(Config(network=network, hidden=16))
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    state = agent.initial_state(B)
    features, mu, a_state = agent.actor(obs, starts, state[0])
    assert features.shape == (T, B, FEATURES) == (T, B, 4608)
    assert mu.shape == (T, B, 4)
    q, c_state = agent.critic(features, priv, action, starts, state[1])
    assert q.shape == (T, B)
    layers = {'fc': 1, 'lstm': 1, 'lstm2': 2, 'lstm3': 3}[network]
    assert a_state[0].shape[:2] == (layers, B) and c_state[0].shape[:2] == (layers, B)
    mask = torch.ones(T, B, 4)
    logp, entropy, q2 = agent.evaluate(obs, priv, action, starts, mask, state)
    assert logp.shape == entropy.shape == q2.shape == (T, B)
    a, lp, q1, _, _, _ = agent.step(obs[0], priv[0], starts[0], state, mask[0])
    assert a.shape == (B, 4) and lp.shape == (B,) and q1.shape == (B,)


@pytest.mark.parametrize('critic', ['q', 'v'])
def test_the_baseline_is_q_at_the_mean_action(critic):
    """step's V: Q(s, mu) from the same recurrent state for a Q critic, V itself for a V critic;
    the critic's state moves on with the action taken."""
    torch.manual_seed(0)
    agent = Agent(Config(hidden=16, critic=critic))
    obs, priv, _ = batch(t=1)
    state, mask, starts = agent.initial_state(B), torch.ones(B, 4), torch.zeros(B, dtype=torch.bool)
    torch.manual_seed(1)
    a, _, q, v, new_state, _ = agent.step(obs[0], priv[0], starts, state, mask)
    _, _, q_mu, v_mu, _, _ = agent.step(obs[0], priv[0], starts, state, mask, deterministic=True)
    with torch.no_grad():
        features, mu, _ = agent.actor(obs, starts[None], state[0])
        q_taken, c_state = agent.critic(features, priv, a[None], starts[None], state[1])
        q_mean, _ = agent.critic(features, priv, mu, starts[None], state[1])
    torch.testing.assert_close(q, q_taken[0])
    torch.testing.assert_close(new_state[1][0], c_state[0])
    torch.testing.assert_close(v, v_mu)
    if critic == 'q':
        torch.testing.assert_close(v, q_mean[0])
        torch.testing.assert_close(q_mu, v_mu)
        assert not torch.allclose(q, v)
    else:
        torch.testing.assert_close(v, q)


def test_critic_input_is_4637_wide_and_reads_the_action():
    agent = Agent(Config(hidden=8))
    assert agent.critic_core.ih[0].in_features == 4608 + 4 + 25
    assert Agent(Config(hidden=8, critic='v')).critic_core.ih[0].in_features == 4608 + 25


def test_lstm_state_is_reset_where_an_episode_starts():
    torch.manual_seed(0)
    agent = Agent(Config(network='lstm2', hidden=16))
    obs, priv, action = batch(t=6)
    starts = torch.zeros(6, B, dtype=torch.bool)
    starts[3, 1] = True                                # env 1 begins a new episode at t = 3
    state = agent.initial_state(B)
    with torch.no_grad():
        _, mu, _ = agent.actor(obs, starts, state[0])
        fresh = agent.initial_state(B)[0]
        _, mu_tail, _ = agent.actor(obs[3:], torch.zeros(3, B, dtype=torch.bool), fresh)
    torch.testing.assert_close(mu[3:, 1], mu_tail[:, 1], rtol=0, atol=1e-6)
    assert not torch.allclose(mu[3:, 0], mu_tail[:, 0], atol=1e-6)   # env 0 remembers


def test_fc_has_no_memory():
    torch.manual_seed(0)
    agent = Agent(Config(network='fc', hidden=16))
    obs, _, _ = batch(t=4)
    with torch.no_grad():
        _, mu, _ = agent.actor(obs, torch.zeros(4, B, dtype=torch.bool), agent.initial_state(B)[0])
        _, mu_last, _ = agent.actor(obs[3:], torch.zeros(1, B, dtype=torch.bool), agent.initial_state(B)[0])
    torch.testing.assert_close(mu[3], mu_last[0])


def test_critic_gradient_does_not_reach_the_actor():
    agent = Agent(Config(hidden=8))
    obs, priv, action = batch(t=2)
    starts = torch.zeros(2, B, dtype=torch.bool)
    logp, _, q = agent.evaluate(obs, priv, action, starts, torch.ones(2, B, 4), agent.initial_state(B))
    q.sum().backward()
    assert all(p.grad is None for p in agent.actor_parameters())
    assert all(p.grad is not None for p in agent.critic_parameters())
    ids = {id(p) for p in agent.actor_parameters()} | {id(p) for p in agent.critic_parameters()}
    assert ids == {id(p) for p in agent.parameters()}
    assert not {id(p) for p in agent.actor_parameters()} & {id(p) for p in agent.critic_parameters()}


def test_a_critic_that_trains_the_encoder_reaches_the_cnn_and_nothing_else_of_the_actor():
    agent = Agent(Config(hidden=8, critic_trains_encoder=True))
    obs, priv, action = batch(t=2)
    starts = torch.zeros(2, B, dtype=torch.bool)
    _, _, q = agent.evaluate(obs, priv, action, starts, torch.ones(2, B, 4), agent.initial_state(B))
    q.sum().backward()
    cnn = {id(p) for p in agent.cnn.parameters()}
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.cnn.parameters())
    assert all(p.grad is None for p in agent.actor_parameters() if id(p) not in cnn)


def test_masked_log_prob_uses_only_the_masked_components():
    mu = torch.zeros(2, 4)
    log_std = torch.zeros(4)
    action = torch.tensor([[1.0, 2.0, 3.0, 9.0], [1.0, 2.0, 3.0, 0.5]], requires_grad=True)
    mask = torch.tensor([[1.0, 1.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    lp = masked_log_prob(mu, log_std, action, mask)
    half_log_2pi = 0.5 * torch.log(torch.tensor(2 * torch.pi))
    torch.testing.assert_close(lp[0], -(1 + 4 + 9) / 2 - 3 * half_log_2pi)
    torch.testing.assert_close(lp[1], -0.125 - half_log_2pi)
    lp.sum().backward()
    assert action.grad[0, 3] == 0 and (action.grad[1, :3] == 0).all()


def test_policy_acts_with_the_mean_and_keeps_its_memory():
    torch.manual_seed(0)
    agent = Agent(Config(hidden=16))
    policy = Policy(agent)
    obs, _, _ = batch(t=1, b=2)
    policy.reset(2)
    a1 = policy.act(obs[0].numpy(), {})
    a2 = policy.act(obs[0].numpy(), {})
    assert a1.shape == (2, 4) and a1.dtype.name == 'float32'
    assert not (a1 == a2).all()                       # the LSTM state moved on
    policy.reset(2)
    assert (policy.act(obs[0].numpy(), {}) == a1).all()
    with torch.no_grad():
        _, mu, _ = agent.actor(obs, torch.ones(1, 2, dtype=torch.bool), agent.initial_state(2)[0])
    torch.testing.assert_close(torch.from_numpy(a1), mu[0])
    a3 = policy.act(obs[0].numpy(), {}, starts=[True, False])   # env 0 starts over
    assert (a3[0] == a1[0]).all() and not (a3[1] == a1[1]).all()


@pytest.mark.parametrize('rho', [0.0, 0.9])
def test_exploration_noise_is_ar1_with_marginal_sigma_on_the_positions(rho):
    """Sampling step after step from Agent.exploration, each step given the last one's noise:
    the position noise has std sigma and lag-1 correlation rho; tau's stays white."""
    agent = Agent(Config(hidden=8, init_log_std=-0.5, noise_correlation=rho))
    g = torch.Generator().manual_seed(0)
    mu = torch.randn(20000, 4, generator=g)
    noise, history = None, []
    with torch.no_grad():
        for _ in range(40):
            mean, log_std = agent.exploration(mu, noise)
            action = mean + log_std.exp() * torch.randn(mu.shape, generator=g)
            noise = action - mu
            history.append(noise)
    last, before = history[-1], history[-2]
    sigma = math.exp(-0.5)
    torch.testing.assert_close(last.std(0), torch.full((4,), sigma), atol=0.02 * sigma, rtol=0)
    corr = ((last * before).mean(0) / (last.std(0) * before.std(0))).tolist()
    assert corr[:3] == pytest.approx([rho] * 3, abs=0.02) and corr[3] == pytest.approx(0.0, abs=0.02)


@pytest.mark.parametrize('rho', [-0.1, 1.0, 1.5])
def test_noise_correlation_outside_zero_to_one_is_refused(rho):
    with pytest.raises(ValueError, match='noise_correlation'):
        Config(noise_correlation=rho).validate()


@pytest.mark.parametrize('network', ['lstm', 'lstm2', 'fc'])
def test_q_slope_is_dq_da_from_the_recurrent_state_the_taken_actions_left(network):
    """q_slope against finite differences: change step t's action alone and rerun the critic
    over the whole sequence; Q at t moves by the slope (in units of value_std)."""
    torch.manual_seed(0)
    agent = Agent(Config(network=network, hidden=16)).set_precision('fp32')
    with torch.no_grad():
        agent.value_std.fill_(2.0)
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    state = agent.initial_state(B)
    with torch.no_grad():
        features, mu, _ = agent.actor(obs, starts, state[0])
        q, _, trace = agent.critic(features, priv, action, starts, state[1], trace=True)
        assert trace is not None
    slope = agent.q_slope(trace, action, mu)
    assert slope.shape == (T, B, 4) and not slope.requires_grad
    t, eps = 2, 1e-2
    numeric = torch.zeros(B, 4)
    for k in range(4):
        moved, below = action.clone(), action.clone()
        moved[t], below[t] = mu[t], mu[t]
        moved[t, :, k] += eps
        below[t, :, k] -= eps
        with torch.no_grad():
            q_up, _ = agent.critic(features, priv, moved, starts, state[1])
            q_down, _ = agent.critic(features, priv, below, starts, state[1])
        numeric[:, k] = (q_up[t] - q_down[t]) / (2 * eps) / agent.value_std
    assert numeric.norm() > 0
    assert (slope[t] - numeric).norm() < 0.01 * numeric.norm()


def test_the_slope_term_trains_the_actors_mean_and_no_critic_parameter():
    from rlp_policy_pkg.ppo import deterministic_pg_loss
    torch.manual_seed(0)
    agent = Agent(Config(hidden=16))
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    out = agent.evaluate(obs, priv, action, starts, torch.ones(T, B, 4), agent.initial_state(B),
                         slope=True)
    mean, slope = out[-2:]
    loss = deterministic_pg_loss(mean, slope)
    assert loss.item() == pytest.approx(deterministic_pg_loss(mean, 100 * slope).item(), rel=1e-5)
    loss.backward()
    assert all(p.grad is None or (p.grad == 0).all() for p in agent.critic_parameters())
    assert agent.mu_head.weight.grad.abs().sum() > 0
    # the gradient on the mean is minus the (unit-RMS) slope: one step of it raises Q
    (g,) = torch.autograd.grad(deterministic_pg_loss(mean, slope), mean)
    cos = torch.nn.functional.cosine_similarity(-g.flatten(), slope.flatten(), dim=0)
    assert cos.item() == pytest.approx(1.0, abs=1e-5)
    # steps outside PPO's clip range get none of it
    inside = torch.rand(T, B, generator=torch.Generator().manual_seed(1)) < 0.5
    (g,) = torch.autograd.grad(deterministic_pg_loss(mean, slope, inside), mean)
    assert (g[~inside] == 0).all() and (g[inside] != 0).any()


@pytest.mark.parametrize('kw', [dict(dpg_coef=-1.0), dict(dpg_coef=0.5, critic='v')])
def test_a_bad_dpg_coef_is_refused(kw):
    with pytest.raises(ValueError, match='dpg_coef'):
        Config(**kw).validate()


# ---- the 'keypoints' encoder (ours) ---------------------------------------------------------
def test_keypoint_encoder_shapes_critic_width_and_step():
    torch.manual_seed(0)
    agent = Agent(Config(encoder='keypoints', keypoints=8, hidden=16))
    assert agent.features == 24
    assert agent.critic_core.ih[0].in_features == 24 + 4 + 25
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    state = agent.initial_state(B)
    features, mu, _ = agent.actor(obs, starts, state[0])
    assert features.shape == (T, B, 24) and mu.shape == (T, B, 4)
    a, lp, q, _, _, _ = agent.step(obs[0], priv[0], starts[0], state, torch.ones(B, 4))
    assert a.shape == (B, 4) and torch.isfinite(lp).all() and torch.isfinite(q).all()


def red_dot_detector(cnn):
    """Weights that make keypoint 0 a sharp detector of red pixels (R high, G and B low)."""
    with torch.no_grad():
        for conv in (cnn.conv1, cnn.conv2, cnn.maps):
            conv.weight.zero_()
            conv.bias.zero_()
        cnn.conv1.weight[0, 0] = 1.0 / 64       # mean of R - G - B over the 8 x 8 window
        cnn.conv1.weight[0, 1] = -1.0 / 64
        cnn.conv1.weight[0, 2] = -1.0 / 64
        cnn.conv2.weight[0, 0, 1, 1] = 1.0
        cnn.maps.weight[0, 0] = 200.0


@pytest.mark.parametrize('x, y', [(10, 80), (48, 48), (70, 20), (90, 5)])
def test_keypoint_follows_a_red_dot_in_image_coordinates(x, y):
    """Keypoint 0's (x, y) is the dot's position in units of 8 px from the image centre."""
    from rlp_policy_pkg.networks import KeypointCNN
    cnn = KeypointCNN(keypoints=4)
    red_dot_detector(cnn)
    img = torch.zeros(1, 3, 96, 96, dtype=torch.uint8)
    img[0, 0, y - 1:y + 2, x - 1:x + 2] = 255
    with torch.no_grad():
        out = cnn(img)[0]
    kx, ky = float(out[0]), float(out[4])
    # sub-cell precision: well inside one 4 px cell of the 24 x 24 grid
    assert abs(kx - (x + 0.5 - 48) / 8) < 0.3, kx
    assert abs(ky - (y + 0.5 - 48) / 8) < 0.3, ky


def test_unknown_encoder_is_refused():
    with pytest.raises(ValueError, match='encoder must be one of'):
        Config(encoder='resnet').validate()
    with pytest.raises(ValueError, match='encoder must be one of'):
        Agent(Config(encoder='resnet'))


def test_bf16_precision_stays_close_to_fp32_and_keeps_heads_in_fp32():
    torch.manual_seed(0)
    agent = Agent(Config(hidden=16))
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    mask = torch.ones(T, B, 4)
    state = agent.initial_state(B)
    with torch.no_grad():
        ref = agent.set_precision('fp32').evaluate(obs, priv, action, starts, mask, state)
        low = agent.set_precision('bf16').evaluate(obs, priv, action, starts, mask, state)
    for a, b in zip(ref, low):
        assert b.dtype == torch.float32
        torch.testing.assert_close(b, a, rtol=0, atol=2e-2)
    assert not torch.equal(ref[2], low[2])          # bf16 did run
    with pytest.raises(ValueError, match='precision'):
        agent.set_precision('fp8')


@pytest.mark.parametrize('encoder', ['conv', 'keypoints'])
def test_channels_last_weights_compute_what_contiguous_ones_do_and_survive_a_checkpoint(encoder, tmp_path):
    """Agent keeps its convolutions channels_last (oneDNN's layout); the layout is speed only:
    the same weights in the plain layout give the same numbers, and a saved and loaded actor
    keeps it."""
    import copy
    from rlp_policy_pkg import checkpoint
    torch.manual_seed(0)
    cfg = Config(hidden=16, encoder=encoder, laser_crop=24 if encoder == 'keypoints' else 0)
    agent = Agent(cfg)
    convs = [m.weight for m in agent.cnn.modules() if isinstance(m, torch.nn.Conv2d)]
    assert all(w.is_contiguous(memory_format=torch.channels_last) for w in convs)
    assert any(not w.is_contiguous() for w in convs)          # (a 1x1 kernel is both)
    plain = copy.deepcopy(agent)
    for m in plain.cnn.modules():
        if isinstance(m, torch.nn.Conv2d):
            m.weight.data = m.weight.data.contiguous()
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    mask = torch.ones(T, B, 4)
    state = agent.initial_state(B)
    for precision in ('fp32', 'bf16'):
        with torch.no_grad():
            a = agent.set_precision(precision).evaluate(obs, priv, action, starts, mask, state)
            b = plain.set_precision(precision).evaluate(obs, priv, action, starts, mask, state)
        for x, y in zip(a, b):
            torch.testing.assert_close(x, y, rtol=1e-5, atol=1e-5)
    path = tmp_path / 'policy.pt'
    checkpoint.save(path, {'format': checkpoint.FORMAT, 'version': checkpoint.VERSION, 'kind': 'policy',
                           'config': cfg.to_dict(), 'model': agent.state_dict(), 'counters': {}})
    loaded = checkpoint.load_actor(path).agent
    assert all(m.weight.is_contiguous(memory_format=torch.channels_last)
               for m in loaded.cnn.modules() if isinstance(m, torch.nn.Conv2d))


def test_value_statistics_move_without_changing_q():
    """PopArt: new running statistics, the head rescaled, every Q the same."""
    torch.manual_seed(0)
    agent = Agent(Config(hidden=16))
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    state = agent.initial_state(B)
    features, _, _ = agent.actor(obs, starts, state[0])
    with torch.no_grad():
        before, _ = agent.critic(features, priv, action, starts, state[1])
        targets = 40.0 + 10.0 * torch.randn(1000)
        for _ in range(40):
            agent.update_value_stats(targets, rate=0.25)
        after, _ = agent.critic(features, priv, action, starts, state[1])
    torch.testing.assert_close(after, before, rtol=0, atol=1e-4)
    assert abs(float(agent.value_mean) - float(targets.mean())) < 0.1
    assert abs(float(agent.value_std) - float(targets.std())) < 0.2
    # ...and the statistics travel with the state dict (training checkpoints)
    assert {'value_mean', 'value_std'} <= set(agent.state_dict())


@pytest.mark.parametrize('tau_init', [0.1, 0.5, 0.9])
def test_sdc_tau_head_starts_at_tau_init(tau_init):
    """The tau step's observation is blank: a fresh actor picks sigmoid(mu_tau) = tau_init there."""
    torch.manual_seed(0)
    agent = Agent(Config(hidden=16, tau_init=tau_init))
    obs = torch.zeros(1, B, 3, 96, 96, dtype=torch.uint8)
    starts = torch.ones(1, B, dtype=torch.bool)
    with torch.no_grad():
        _, mu, _ = agent.actor(obs, starts, agent.initial_state(B)[0])
    torch.testing.assert_close(torch.sigmoid(mu[..., 3]), torch.full((1, B), tau_init), atol=0.01, rtol=0)


@pytest.mark.parametrize('tau_init', [0.0, 1.0, -0.2])
def test_tau_init_outside_the_open_unit_interval_is_refused(tau_init):
    with pytest.raises(ValueError, match='tau_init'):
        Config(tau_init=tau_init).validate()


def test_feature_norm_standardizes_what_varies():
    """FeatureNorm: after a first update its outputs have mean 0 and std 1 per input (up to
    the gain cap for inputs that never vary), and later updates move the statistics by `rate`."""
    from rlp_policy_pkg.networks import FeatureNorm
    g = torch.Generator().manual_seed(0)
    x = torch.cat([5.0 + 0.1 * torch.randn(4096, 3, generator=g), torch.full((4096, 1), 0.38)], 1)
    norm = FeatureNorm(4)
    torch.testing.assert_close(norm(x), x / (1 + FeatureNorm.EPS) ** 0.5)     # identity at start
    norm.update(x, rate=0.25)                                               # the first call sets them
    y = norm(x)
    torch.testing.assert_close(y[:, :3].mean(0), torch.zeros(3), atol=1e-4, rtol=0)
    torch.testing.assert_close(y[:, :3].std(0), torch.full((3,), (0.01 / (0.01 + FeatureNorm.EPS)) ** 0.5),
                               atol=0.01, rtol=0)
    assert y[:, 3].abs().max() < 1e-4                                       # a constant input is 0
    norm.update(x + 1.0, rate=0.25)
    torch.testing.assert_close(norm.mean[:3], x[:, :3].mean(0) + 0.25, atol=1e-4, rtol=0)


@pytest.mark.parametrize('network', ['fc', 'lstm', 'lstm2'])
def test_input_norm_builds_every_network_and_gives_the_critic_state_columns_their_own_scale(network):
    agent = Agent(Config(hidden=16, network=network, input_norm=True))
    weight = agent.critic_core.input_layer.weight
    state_cols = weight[:, FEATURES:]
    # an orthogonal init for the 29 state and action columns alone: singular values all 1
    singular = torch.linalg.svdvals(state_cols)
    torch.testing.assert_close(singular, torch.ones_like(singular))
    assert weight[:, :FEATURES].norm(dim=0).mean() < 0.2
    obs, priv, action = batch()
    agent.update_input_stats(obs, priv, rate=1.0)
    _, _, q = agent.evaluate(obs, priv, action, torch.zeros(T, B, dtype=torch.bool),
                             torch.ones(T, B, 4), agent.initial_state(B))
    assert q.shape == (T, B) and torch.isfinite(q).all()


def test_input_norm_feeds_standardized_features_and_exports_with_the_actor(tmp_path):
    from rlp_policy_pkg import checkpoint
    torch.manual_seed(0)
    cfg = Config(hidden=16, input_norm=True)
    agent = Agent(cfg)
    obs, priv, action = batch()
    agent.update_input_stats(obs, priv, rate=1.0)
    starts = torch.zeros(T, B, dtype=torch.bool)
    with torch.no_grad():
        features, _, _ = agent.actor(obs, starts, agent.initial_state(B)[0])
    flat = features.reshape(-1, FEATURES)
    varying = agent.feature_norm.var > 1e-2
    assert varying.any()
    torch.testing.assert_close(flat.mean(0), torch.zeros(FEATURES), atol=1e-3, rtol=0)
    assert abs(float(flat[:, varying].std(0).mean()) - 1.0) < 0.05
    torch.testing.assert_close(agent.state_norm.mean, priv.reshape(-1, 25).mean(0))
    # the statistics belong to the actor: a policy checkpoint carries them
    path = tmp_path / 'policy.pt'
    checkpoint.save(path, {'format': checkpoint.FORMAT, 'version': checkpoint.VERSION, 'kind': 'policy',
                           'config': cfg.to_dict(), 'model': agent.state_dict(), 'counters': {}})
    policy = checkpoint.load_actor(path)
    torch.testing.assert_close(policy.agent.feature_norm.mean, agent.feature_norm.mean)


def board_with_dot(dot=(30, 40), board=(20, 20, 70, 70)):
    """A white board on a dark background with a 3 x 3 pure red dot centred at `dot` (x, y)."""
    img = torch.full((3, 96, 96), 60, dtype=torch.uint8)
    x0, y0, x1, y1 = board
    img[:, y0:y1, x0:x1] = 255
    x, y = dot
    img[:, y - 1:y + 2, x - 1:x + 2] = torch.tensor([255, 0, 0], dtype=torch.uint8).view(3, 1, 1)
    return img


def test_the_laser_is_found_on_the_board_and_red_background_is_not_the_laser():
    from rlp_policy_pkg.networks import locate_laser
    on_board = board_with_dot((30, 40))
    red_background = on_board.clone()
    red_background[:, 80:90, 5:15] = torch.tensor([250, 10, 10], dtype=torch.uint8).view(3, 1, 1)
    dark_red_on_board = board_with_dot((50, 50))
    dark_red_on_board[:, 49:52, 49:52] = torch.tensor([150, 0, 0], dtype=torch.uint8).view(3, 1, 1)
    no_dot = board_with_dot((30, 40))
    no_dot[:, 39:42, 29:32] = 255
    centre, seen = locate_laser(torch.stack([on_board, red_background, dark_red_on_board, no_dot]))
    assert seen.tolist() == [True, True, False, False]
    torch.testing.assert_close(centre[:2], torch.tensor([[30.0, 40.0], [30.0, 40.0]]))
    torch.testing.assert_close(centre[2:], torch.full((2, 2), 47.5))     # unseen: the image centre


def test_the_laser_is_where_prr_sees_it_on_simulated_frames():
    """On the SPR env's observations (random actions, full randomization) the dot found in
    I_reduce is PRR's laser centroid (info['laser_pixel']) to a fraction of a pixel."""
    import numpy as np
    from rlp_policy_pkg.networks import locate_laser
    from rlp_policy_pkg.vector_env import SPRVectorEnv
    env = SPRVectorEnv(8, tau=1.0, seed=5)
    rng = np.random.default_rng(5)
    try:
        env.reset()
        found = 0
        for _ in range(25):
            obs, _, _, _, info = env.step(rng.normal(0, 1.5, (8, 4)).astype(np.float32))
            centre, seen = locate_laser(torch.as_tensor(obs))
            prr = info['laser_pixel']
            assert seen.numpy().tolist() == np.isfinite(prr).all(1).tolist()
            ok = seen.numpy()
            assert np.abs(centre.numpy()[ok] - prr[ok]).max(initial=0) <= 0.25
            found += ok.sum()
    finally:
        env.close()
    assert found >= 150


def test_the_numpy_and_torch_forms_of_the_laser_search_give_the_same_numbers():
    """locate_laser runs numpy on the CPU and torch elsewhere (CUDA): the same dot, bit for bit,
    on simulated frames, on noise (thousands of candidates, many near a board pixel) and on
    dots at the image's edges, where the board test's window leaves the image."""
    import numpy as np
    from rlp_policy_pkg.networks import _locate_laser_numpy, _locate_laser_torch
    from rlp_policy_pkg.vector_env import SPRVectorEnv
    env = SPRVectorEnv(8, tau=1.0, seed=7)
    rng = np.random.default_rng(7)
    try:
        frames = [env.reset()[0]]
        for _ in range(10):
            frames.append(env.step(rng.normal(0, 1.5, (8, 4)).astype(np.float32))[0])
    finally:
        env.close()
    edges = torch.stack([board_with_dot(dot, board=(0, 0, 96, 96))
                         for dot in ((1, 1), (94, 94), (1, 94), (94, 48))])
    noise = torch.as_tensor(rng.integers(0, 256, (8, 3, 96, 96), dtype=np.uint8))
    blank = torch.zeros((2, 3, 96, 96), dtype=torch.uint8)
    batches = [torch.as_tensor(np.concatenate(frames)), edges, noise, blank]
    for obs in batches:
        centre_np, seen_np = _locate_laser_numpy(obs.numpy())
        centre, seen = _locate_laser_torch(obs)
        assert seen.tolist() == seen_np.tolist()
        assert torch.equal(centre, torch.from_numpy(centre_np))
    assert seen_np.sum() == 0 and _locate_laser_numpy(noise.numpy())[1].all()
    assert _locate_laser_numpy(edges.numpy())[1].all()


def test_the_crop_is_centred_on_the_nearest_pixel_and_filled_outside_the_image():
    from rlp_policy_pkg.networks import crop_at
    img = torch.arange(96 * 96, dtype=torch.int64).view(1, 1, 96, 96)
    crop = crop_at(img.expand(2, 1, 96, 96), torch.tensor([[30.4, 40.6], [1.0, 94.0]]), 8, fill=-1)
    assert crop.shape == (2, 1, 8, 8)
    assert int(crop[0, 0, 4, 4]) == 41 * 96 + 30             # the window's pixel (4, 4) is the dot's
    assert int(crop[0, 0, 0, 0]) == 37 * 96 + 26
    assert int(crop[1, 0, 4, 4]) == 94 * 96 + 1
    # columns -3..4 and rows 90..97 of the image: three columns and two rows lie off it
    assert (crop[1, 0, :, :3] == -1).all() and (crop[1, 0, 6:] == -1).all()
    assert (crop[1, 0, :6, 3:] >= 0).all()


def test_the_laser_crop_encoder_sees_the_window_around_the_dot():
    """laser_crop: the features grow by the crop CNN's and the dot's position; they change
    when the stroke next to the dot changes and not when something far from the dot does."""
    torch.manual_seed(0)
    agent = Agent(Config(encoder='keypoints', keypoints=8, hidden=16, laser_crop=16))
    assert agent.features == 24 + 32 * 4 * 4 + 3
    assert agent.critic_core.ih[0].in_features == agent.features + 4 + 25
    img = board_with_dot((40, 40))
    near, far = img.clone(), img.clone()
    near[:, 43:45, 36:44] = 0                    # a stroke just below the dot
    far[:, 64:66, 60:68] = 0                     # the same stroke 24 px away
    with torch.no_grad():
        plain, f_near, f_far = agent.cnn(torch.stack([img, near, far]))
        base = agent.cnn.base(img[None])[0]
    local = slice(24, 24 + 512)
    assert not torch.equal(f_near[local], plain[local])
    torch.testing.assert_close(f_far[local], plain[local])
    torch.testing.assert_close(plain[:24], base)
    torch.testing.assert_close(plain[-3:], torch.tensor([(40 - 47.5) / 8, (40 - 47.5) / 8, 1.0]))
    obs, priv, action = batch()
    starts = torch.zeros(T, B, dtype=torch.bool)
    a, lp, q, _, _, _ = agent.step(obs[0], priv[0], starts[0], agent.initial_state(B), torch.ones(B, 4))
    assert a.shape == (B, 4) and torch.isfinite(lp).all() and torch.isfinite(q).all()


@pytest.mark.parametrize('size', [10, 100, -4])
def test_a_bad_laser_crop_is_refused(size):
    with pytest.raises(ValueError, match='laser_crop'):
        Agent(Config(laser_crop=size))
