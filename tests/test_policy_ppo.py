"""PPO (paper eqs. 7-10) with GAE, rollouts with recurrent state, curricula."""
import copy
import math

import pytest
import torch

from rlp_policy_pkg import ppo
from rlp_policy_pkg.config import Config, recipe
from rlp_policy_pkg.curricula import Curriculum
from rlp_policy_pkg.rollout import RolloutCollector
from rlp_policy_pkg.networks import FEATURES, Agent
from rlp_policy_pkg.toy_env import ToyVectorEnv
from rlp_policy_pkg.trainer import Trainer


pytestmark = pytest.mark.usefixtures('one_torch_thread')


def tiny(**kw):
    base = dict(hidden=16, rollout_frames=96, envs_per_worker=3, seq_len=8, minibatch_frames=24,
                epochs=2, max_steps=12, curriculum='sdc', total_frames=960)
    base.update(kw)
    return Config(**base)


def test_paper_defaults():
    cfg = recipe('paper')
    assert (cfg.c1, cfg.c2, cfg.gamma) == (1.0, 0.01, 0.99)
    assert (cfg.actor_lr, cfg.critic_lr) == (5e-5, 1e-3)
    assert (cfg.minibatch_frames, cfg.epochs, cfg.rollout_frames, cfg.total_frames) == (256, 5, 4096, 10**7)
    assert cfg.beta == 0.05 and cfg.clip_eps == 0.2 and cfg.network == 'lstm'
    cfg.validate(1)
    with pytest.raises(ValueError):
        Config(rollout_frames=100).validate(1)
    assert cfg.encoder == 'conv'                  # the paper's Actor-CNN


def test_keypoints_recipe_is_the_paper_with_the_shipped_actor_shape():
    cfg = recipe('keypoints', seed=3)
    paper = recipe('paper', seed=3)
    assert (cfg.encoder, cfg.hidden) == ('keypoints', 128)
    differ = {k for k, v in cfg.to_dict().items() if paper.to_dict()[k] != v}
    assert differ == {'encoder', 'hidden'}
    cfg.validate(1)


def test_gae_on_a_hand_example():
    rewards = torch.tensor([[1.0], [2.0], [3.0]])
    q = torch.tensor([[0.5], [1.0], [1.5]])
    boot_q = torch.tensor([[1.0], [0.0], [2.0]])       # step 1 ends its episode (terminal)
    dones = torch.tensor([[False], [True], [False]])
    adv = ppo.gae(rewards, q, boot_q, dones, gamma=0.5, lam=0.5)
    # delta = r + 0.5 boot_q - q = 1.0, 1.0, 2.5; A2 = 2.5, A1 = 1.0 (cut), A0 = 1.0 + 0.25 * 1.0
    torch.testing.assert_close(adv, torch.tensor([[1.25], [1.0], [2.5]]))
    cfg = Config(gamma=0.5)
    v = torch.tensor([[0.25], [0.5], [1.0]])
    buf = {'rewards': rewards, 'boot_q': boot_q, 'q': q, 'v': v, 'boot_v': boot_q}
    torch.testing.assert_close(ppo.q_targets(cfg, buf, adv), torch.tensor([[1.5], [2.0], [4.0]]))
    cfg.q_target = 'lambda'
    torch.testing.assert_close(ppo.q_targets(cfg, buf, adv), adv + v)
    cfg.baseline = 'taken_action'
    torch.testing.assert_close(ppo.q_targets(cfg, buf, adv), adv + q)


def test_a_perfect_q_critic_leaves_the_taken_action_baseline_no_signal():
    """One-step episodes (a bandit), Q exact: GAE over Q of the taken actions is 0 for every
    action, good or bad; the mean-action baseline ranks the actions by their reward."""
    rewards = torch.tensor([[1.0, 0.2, 0.6, 0.0]])      # four envs' actions, one step each
    q = rewards.clone()                                 # a perfect Q(s, a)
    v = torch.full_like(rewards, 0.5)                   # Q(s, mu(s)) at the mean action
    buf = {'rewards': rewards, 'q': q, 'v': v, 'boot_q': torch.zeros_like(q),
           'boot_v': torch.zeros_like(q), 'dones': torch.ones_like(q, dtype=torch.bool)}
    taken = ppo.gae(rewards, *ppo.baseline(Config(baseline='taken_action'), buf)[:2],
                    buf['dones'], 0.99, 0.95)
    mean = ppo.gae(rewards, *ppo.baseline(Config(), buf)[:2], buf['dones'], 0.99, 0.95)
    assert (taken == 0).all()
    torch.testing.assert_close(mean, rewards - 0.5)


def test_clipped_surrogate_on_a_hand_example():
    ratio = torch.tensor([0.5, 1.0, 1.5, 1.5])
    adv = torch.tensor([1.0, -1.0, 2.0, -1.0])
    # min(ratio A, clip(ratio, 0.8, 1.2) A) = 0.5, -1.0, 2.4, -1.5
    loss = ppo.clipped_surrogate(ratio, adv, 0.2)
    assert loss.item() == pytest.approx(-(0.5 - 1.0 + 2.4 - 1.5) / 4)


def test_curricula_schedules():
    assert [Curriculum('eie', 100).tau(f) for f in (0, 50, 500)] == [0.0, 0.0, 0.0]
    assert [Curriculum('ere', 100).tau(f) for f in (0, 50, 500)] == [1.0, 1.0, 1.0]
    assert [Curriculum('lic', 100).tau(f) for f in (0, 25, 100, 500)] == [0.0, 0.25, 1.0, 1.0]
    sdc = Curriculum('SDC', 100)
    assert sdc.tau(10) is None and sdc.tau_mode == 'policy'
    assert Curriculum('lic', 1).tau_mode == 'fixed'
    with pytest.raises(ValueError):
        Curriculum('abc', 1)


def test_lic_sets_the_env_level_and_tau_is_logged_every_iteration():
    cfg = tiny(curriculum='lic', total_frames=384)
    trainer = Trainer(cfg, env=ToyVectorEnv(3, max_steps=12, seed=0))
    taus = []
    for _ in range(3):
        m = trainer.train_iteration()
        taus.append(m['tau'])
        assert trainer.env._tau == pytest.approx((trainer.frames - 96) / 384)
    assert taus == pytest.approx([0.0, 0.25, 0.5])
    sdc = Trainer(tiny(), env=ToyVectorEnv(3, max_steps=12, tau_mode='policy', seed=0))
    m = sdc.train_iteration()
    assert 0.0 < m['tau'] < 1.0                        # the policy's own choice, sigmoid(a[3])


def collect(cfg, env, seed=0, precision='fp32'):
    torch.manual_seed(seed)
    agent = Agent(cfg).set_precision(precision)
    collector = RolloutCollector(env, agent, cfg)
    collector.restart(seed)
    buf, stats = collector.collect(cfg.rollout_frames // cfg.envs_per_worker)
    return agent, buf


@pytest.mark.parametrize('network, rho', [('lstm', 0.0), ('lstm2', 0.0), ('fc', 0.0), ('lstm', 0.9)])
def test_update_recomputes_the_rollouts_log_probs_and_q_values(network, rho):
    """Same parameters: the training sequences reproduce the rollout's numbers to 1e-5, with
    white and with correlated exploration noise (the recorded previous noise is an input)."""
    cfg = tiny(network=network, rollout_frames=192, noise_correlation=rho)
    env = ToyVectorEnv(3, max_steps=12, tau_mode='policy', end_prob=0.1, seed=3)
    agent, buf = collect(cfg, env)
    seqs = ppo.prepare(cfg, buf)
    starts = seqs['starts']
    # Episode boundaries inside sequences, sequences that begin mid-episode, and SDC tau steps.
    assert starts[1:].any() and (~starts[0]).any() and (seqs['masks'][..., 3] == 1).any()
    assert (seqs['state0'][0].abs().sum((0, 2)) > 0).any() or network == 'fc'
    with torch.no_grad():
        logp, _, q = agent.evaluate(seqs['obs'], seqs['priv'], seqs['actions'], starts,
                                    seqs['masks'], tuple(zip(seqs['state0'][::2], seqs['state0'][1::2])),
                                    prev_noise=seqs['prev_noise'])
        torch.testing.assert_close(logp, seqs['logp'], rtol=0, atol=1e-5)
        torch.testing.assert_close(q, seqs['q'], rtol=0, atol=1e-5)
        idx = torch.tensor([5, 0, 3])                  # a minibatch, as update() takes them
        ah, ac, ch, cc = (s[:, idx] for s in seqs['state0'])
        logp_mb, _, q_mb = agent.evaluate(seqs['obs'][:, idx], seqs['priv'][:, idx],
                                          seqs['actions'][:, idx], starts[:, idx],
                                          seqs['masks'][:, idx], ((ah, ac), (ch, cc)),
                                          prev_noise=seqs['prev_noise'][:, idx])
        torch.testing.assert_close(logp_mb, seqs['logp'][:, idx], rtol=0, atol=1e-5)
        torch.testing.assert_close(q_mb, seqs['q'][:, idx], rtol=0, atol=1e-5)
    # boot_q / boot_v are the next step's recorded Q / V within an episode
    cont = ~buf['dones'][:-1]
    torch.testing.assert_close(buf['boot_q'][:-1][cont], buf['q'][1:][cont])
    torch.testing.assert_close(buf['boot_v'][:-1][cont], buf['v'][1:][cont])


def test_correlated_noise_is_carried_within_episodes_and_reset_at_their_starts():
    """The rollout records each step's previous noise: the last step's action - mu on its
    position components, zero at an episode's start and after an SDC tau step."""
    cfg = tiny(rollout_frames=192, noise_correlation=0.9)
    env = ToyVectorEnv(3, max_steps=12, tau_mode='policy', end_prob=0.1, seed=3)
    agent, buf = collect(cfg, env)
    prev = buf['prev_noise']
    assert (prev[..., 3] == 0).all()
    assert (prev[buf['starts']] == 0).all() and buf['starts'][1:].any()
    after_tau = torch.zeros_like(buf['starts'])
    after_tau[1:] = buf['masks'][:-1, :, 3] == 1
    assert after_tau.any() and (prev[after_tau] == 0).all()
    carried = ~buf['starts'][1:] & ~after_tau[1:]
    assert carried.any() and (prev[1:][carried][:, :3] != 0).all()
    with torch.no_grad():           # the carried noise is the previous step's action - mu
        _, mu, _ = agent.actor(buf['obs'], buf['starts'], agent.initial_state(3)[0])
    noise = (buf['actions'] - mu)[:-1][carried][:, :3]
    torch.testing.assert_close(prev[1:][carried][:, :3], noise, rtol=0, atol=1e-5)


def recompute(agent, seqs):
    """The update's log-probabilities and Q of the whole rollout, from its recorded states."""
    with torch.no_grad():
        logp, _, q = agent.evaluate(seqs['obs'], seqs['priv'], seqs['actions'], seqs['starts'],
                                    seqs['masks'], tuple(zip(seqs['state0'][::2], seqs['state0'][1::2])),
                                    prev_noise=seqs['prev_noise'])
    return logp, q


def test_the_critic_can_see_where_the_laser_and_the_next_pattern_pixel_are():
    """With critic_next_pixel the privileged state the rollout records (and the critic reads)
    ends with the aux targets of the same frame, 0 where unknown; the update recomputes Q."""
    from rlp_policy_pkg.vector_env import SPRVectorEnv
    cfg = tiny(envs_per_worker=2, rollout_frames=32, seq_len=8, minibatch_frames=16,
               critic_next_pixel=True, aux_coef=1.0, curriculum='ere')
    env = SPRVectorEnv(2, tau=1.0, seed=0, next_pixel=True)
    try:
        agent, buf = collect(cfg, env)
    finally:
        env.close()
    assert agent.critic_core.input_layer.in_features == FEATURES + 25 + 4 + 4
    assert buf['priv'].shape[-1] == 29
    torch.testing.assert_close(buf['priv'][..., 25:], torch.nan_to_num(buf['aux']))
    assert (buf['priv'][..., 25:] != 0).any()
    seqs = ppo.prepare(cfg, buf)
    _, q = recompute(agent, seqs)
    torch.testing.assert_close(q, seqs['q'], rtol=0, atol=1e-5)


def test_the_update_recomputes_the_rollouts_numbers_with_the_laser_crop():
    """laser_crop on the real SPR env, in bf16 as training runs: the window around the dot is
    found from each frame alone, so the training sequences reproduce the rollout's
    log-probabilities and Q, and one update step changes the crop CNN."""
    from rlp_policy_pkg.vector_env import SPRVectorEnv
    cfg = tiny(envs_per_worker=2, rollout_frames=32, seq_len=8, minibatch_frames=16,
               encoder='keypoints', laser_crop=16, curriculum='ere')
    env = SPRVectorEnv(2, tau=1.0, seed=0)
    try:
        agent, buf = collect(cfg, env, precision='bf16')
    finally:
        env.close()
    seqs = ppo.prepare(cfg, buf)
    logp, q = recompute(agent, seqs)
    torch.testing.assert_close(logp, seqs['logp'], rtol=0, atol=1e-5)
    torch.testing.assert_close(q, seqs['q'], rtol=0, atol=1e-5)
    before = agent.cnn.conv1.weight.detach().clone()
    opt_a, opt_c = ppo.make_optimizers(agent, cfg)
    ppo.update(agent, opt_a, opt_c, seqs, cfg)
    assert not torch.equal(agent.cnn.conv1.weight, before)


def adam_steps(opt):
    return {int(state['step']) for state in opt.state.values()}


def test_target_kl_stops_the_actor_once_the_policy_has_moved_that_far():
    """target_kl: the actor steps until a minibatch's KL to the rollout policy passes it, and
    then only the critic learns for the rest of the update; off (0), every minibatch steps
    both, as the paper's fixed epochs."""
    n_mb = 4 * 12 // 3                                       # epochs x sequences / per minibatch
    after = {}
    for target in (0.0, 1e-3):
        cfg = tiny(epochs=4, actor_lr=1e-3, target_kl=target)
        agent, buf = collect(cfg, ToyVectorEnv(3, max_steps=12, tau_mode='policy', seed=0))
        seqs = ppo.prepare(cfg, buf)
        opt_actor, opt_critic = ppo.make_optimizers(agent, cfg)
        metrics = ppo.update(agent, opt_actor, opt_critic, seqs, cfg)
        logp, _ = recompute(agent, seqs)
        logratio = logp - seqs['logp']
        after[target] = ((logratio.exp() - 1) - logratio).mean().item()
        assert adam_steps(opt_critic) == {n_mb}
        (actor_steps,) = adam_steps(opt_actor)
        assert metrics['actor_steps'] == pytest.approx(actor_steps / n_mb)
        if target == 0:
            assert actor_steps == n_mb
        else:
            assert 1 <= actor_steps < n_mb
    assert after[1e-3] < 3e-3 < after[0.0]          # it stops near the target
    with pytest.raises(ValueError, match='target_kl'):
        tiny(target_kl=-0.01).validate()


@pytest.mark.parametrize('critic_trains_encoder', [False, True])
def test_a_stopped_actor_is_evaluated_once_and_the_critic_learns_as_before(critic_trains_encoder):
    """Once the actor has stopped, the critic's minibatches read Agent.fixed_actor's outputs
    over the rollout: the same numbers as evaluating each minibatch in full, and the same
    critic after an update as a loop that does so."""
    cfg = tiny(epochs=3, critic_trains_encoder=critic_trains_encoder)
    agent, buf = collect(cfg, ToyVectorEnv(3, max_steps=12, tau_mode='policy', seed=0))
    seqs = ppo.prepare(cfg, buf)
    _, logp, _ = agent.fixed_actor(seqs['obs'], seqs['actions'], seqs['starts'], seqs['masks'],
                                   seqs['state0'][:2], seqs['prev_noise'], chunk=5)
    torch.testing.assert_close(logp, recompute(agent, seqs)[0], rtol=0, atol=1e-6)

    twin = copy.deepcopy(agent)
    opt_actor, opt_critic = ppo.make_optimizers(agent, cfg)
    torch.manual_seed(1)
    ppo.update(agent, opt_actor, opt_critic, seqs, cfg, train_actor=False)
    _, twin_critic = ppo.make_optimizers(twin, cfg)
    torch.manual_seed(1)                                     # the same minibatches
    n_seq, per_mb = seqs['obs'].shape[1], cfg.minibatch_frames // cfg.seq_len
    for _ in range(cfg.epochs):
        perm = torch.randperm(n_seq)
        for start in range(0, n_seq, per_mb):
            idx = perm[start:start + per_mb]
            mb = {k: v[:, idx] for k, v in seqs.items() if k != 'state0'}
            (ah, ac, ch, cc) = (s[:, idx] for s in seqs['state0'])
            q = twin.evaluate(mb['obs'], mb['priv'], mb['actions'], mb['starts'], mb['masks'],
                              ((ah, ac), (ch, cc)), prev_noise=mb['prev_noise'])[2]
            twin_critic.zero_grad(set_to_none=True)
            ((q - mb['targets']) ** 2).mean().backward()
            torch.nn.utils.clip_grad_norm_(twin.critic_parameters(), cfg.max_grad_norm)
            twin_critic.step()
    for a, b in zip(agent.critic_parameters(), twin.critic_parameters()):
        torch.testing.assert_close(a, b, rtol=0, atol=1e-5)
    for a, b in zip(agent.actor_parameters(), twin.actor_parameters()):
        assert torch.equal(a, b)


def test_tau_steps_train_only_tau_and_other_steps_only_positions():
    cfg = tiny(rollout_frames=192)
    env = ToyVectorEnv(3, max_steps=12, tau_mode='policy', seed=1)
    agent, buf = collect(cfg, env)
    tau_steps = buf['masks'][..., 3] == 1
    assert tau_steps.any() and (buf['masks'][tau_steps] == torch.tensor([0., 0, 0, 1])).all()
    assert (buf['masks'][~tau_steps] == torch.tensor([1., 1, 1, 0])).all()
    seqs = ppo.prepare(cfg, buf)
    state = tuple(zip(seqs['state0'][::2], seqs['state0'][1::2]))
    logp, _, _ = agent.evaluate(seqs['obs'], seqs['priv'], seqs['actions'], seqs['starts'],
                                seqs['masks'], state)
    tau_seq = seqs['masks'][..., 3] == 1
    g_tau = torch.autograd.grad(logp[tau_seq].sum(), agent.log_std, retain_graph=True)[0]
    g_pos = torch.autograd.grad(logp[~tau_seq].sum(), agent.log_std)[0]
    assert (g_tau[:3] == 0).all() and g_tau[3] != 0
    assert (g_pos[3] == 0).all() and (g_pos[:3] != 0).all()
    # fixed curricula never train tau
    cfg2 = tiny(curriculum='ere', rollout_frames=96)
    _, buf2 = collect(cfg2, ToyVectorEnv(3, max_steps=12, tau=1.0, seed=1))
    assert (buf2['masks'] == torch.tensor([1., 1, 1, 0])).all()


def test_a_time_limit_bootstraps_from_the_final_observation():
    env = ToyVectorEnv(3, max_steps=6, end_prob=0.0, seed=0)
    _, buf = collect(tiny(curriculum='eie', rollout_frames=96), env)
    truncated = buf['dones']
    assert truncated.any()
    assert (buf['boot_q'][truncated] != 0).all() and (buf['boot_v'][truncated] != 0).all()
    _, buf = collect(tiny(curriculum='eie', rollout_frames=96, bootstrap_truncated=False),
                     ToyVectorEnv(3, max_steps=6, end_prob=0.0, seed=0))
    assert (buf['boot_q'][buf['dones']] == 0).all()


def test_an_iteration_updates_the_networks_and_reports_every_metric():
    cfg = tiny()
    trainer = Trainer(cfg, env=ToyVectorEnv(3, max_steps=12, tau_mode='policy', seed=0))
    before = [p.detach().clone() for p in trainer.agent.parameters()]
    m = trainer.train_iteration()
    assert all(not torch.equal(a, b) for a, b in zip(before, trainer.agent.parameters()))
    for key in ('policy_loss', 'q_loss', 'entropy', 'approx_kl', 'clip_frac', 'explained_variance',
                'actor_steps', 'fps', 'env_time', 'inference_time', 'update_time'):
        assert math.isfinite(m[key]), key
    assert m['frames'] == 96 and m['iteration'] == 1


def test_a_frozen_actor_lets_only_the_critic_learn():
    """actor_frozen_frames: the critic warms up beside an --init actor that stays as it was."""
    cfg = tiny(actor_frozen_frames=96)
    trainer = Trainer(cfg, env=ToyVectorEnv(3, max_steps=12, tau_mode='policy', seed=0))
    actor = [p.detach().clone() for p in trainer.agent.actor_parameters()]
    critic = [p.detach().clone() for p in trainer.agent.critic_parameters()]
    trainer.train_iteration()                                # frames 0 -> 96: frozen
    assert all(torch.equal(a, b) for a, b in zip(actor, trainer.agent.actor_parameters()))
    assert all(not torch.equal(a, b) for a, b in zip(critic, trainer.agent.critic_parameters()))
    trainer.train_iteration()                                # from frame 96 the actor learns
    assert all(not torch.equal(a, b) for a, b in zip(actor, trainer.agent.actor_parameters()))


def test_encoder_lr_gives_the_cnn_its_own_rate_in_the_actors_adam():
    agent = Agent(tiny())
    opt_actor, _ = ppo.make_optimizers(agent, tiny())
    assert [g['lr'] for g in opt_actor.param_groups] == [tiny().actor_lr]
    opt_actor, _ = ppo.make_optimizers(agent, tiny(actor_lr=1e-3, encoder_lr=5e-5))
    encoder, rest = opt_actor.param_groups
    assert (encoder['lr'], rest['lr']) == (5e-5, 1e-3)
    assert {id(p) for p in encoder['params']} == {id(p) for p in agent.cnn.parameters()}
    assert ({id(p) for p in encoder['params'] + rest['params']}
            == {id(p) for p in agent.actor_parameters()})
    with pytest.raises(ValueError, match='encoder_lr'):
        tiny(encoder_lr=0.0).validate()


def test_the_auxiliary_loss_teaches_the_encoder_where_things_are():
    """aux_coef > 0: the rollout keeps PRR's laser and next pattern pixel as [-1, 1] targets
    and the update lowers the head's error on them; aux_coef = 0 builds no head (the paper)."""
    from rlp_policy_pkg.vector_env import SPRVectorEnv
    assert Agent(tiny()).aux_head is None
    cfg = tiny(aux_coef=1.0, rollout_frames=96, epochs=8, actor_lr=1e-3)
    agent, buf = collect(cfg, SPRVectorEnv(3, tau_mode='policy', seed=0, next_pixel=True))
    aux = buf['aux']
    seen = torch.isfinite(aux)
    assert seen.any() and (aux[seen].abs() <= 1).all()
    assert not seen[buf['masks'][..., 3] == 1].any()         # tau steps have no targets
    seqs = ppo.prepare(cfg, buf)
    state = tuple(zip(seqs['state0'][::2], seqs['state0'][1::2]))

    def error():
        with torch.no_grad():
            pred = agent.evaluate(seqs['obs'], seqs['priv'], seqs['actions'], seqs['starts'],
                                  seqs['masks'], state, aux=True)[3]
        return ppo.masked_mse(pred, seqs['aux']).item()

    before = error()
    opt_actor, opt_critic = ppo.make_optimizers(agent, cfg)
    metrics = ppo.update(agent, opt_actor, opt_critic, seqs, cfg)
    assert metrics['aux_loss'] > 0
    assert error() < 0.7 * before


def test_masked_mse_ignores_unknown_targets():
    pred = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    target = torch.tensor([[0.0, float('nan')], [3.0, float('nan')]])
    assert ppo.masked_mse(pred, target).item() == pytest.approx(0.5)
    assert ppo.masked_mse(pred, torch.full_like(pred, float('nan'))).item() == 0.0
