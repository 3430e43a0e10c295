"""PPO with a Q critic, paper eqs. 7-10, and GAE.

    phi_t   = pi_w(a_t | o_t) / pi_w_old(a_t | o_t)                                   (7)
    L^CLIP  = E[min(phi_t A_t, clip(phi_t, 1 - eps, 1 + eps) A_t)]                    (8)
    L^QF    = (r_t + gamma Q_old(s_t+1, a_t+1) - Q(s_t, a_t))^2                          (9)
    maximize  L^CLIP - c1 L^QF + c2 S                                                  (10)

A_t is GAE over delta_t = r_t + gamma V(s_t+1) - V(s_t) with the baseline V(s) = Q(s, mu(s)),
Q at the actor's mean action (ours, Config.baseline = 'mean_action'; for a V critic, V itself).
The paper's text reads as GAE over Q(s_t, a_t) of the taken actions ('taken_action'), but Q of
the action taken already holds that action's effect: E[A_t | s_t, a_t] = 0 for a true Q, so the
policy gradient has only the critic's errors to follow (results/README, issue 14).
Log-probabilities use only the components a step acts with (rollout masks): tau alone on SDC
tau steps, the position deltas elsewhere. With Config.aux_coef > 0 the update also fits the
auxiliary head (networks.Agent.aux_head) to the rollout's 'aux' targets; with Config.dpg_coef
> 0 it also moves the mean position action up the Q critic's slope (deterministic_pg_loss).
"""
import torch

from .networks import POSITION_MASK
from .rollout import to_sequences

VALUE_STATS_RATE = 0.25      # ours: weight of each rollout's targets in the value statistics


def gae(rewards, q, boot_q, dones, gamma, lam):
    """(T, E) tensors -> advantages (T, E).

    boot_q[t] is the Q of the step after t (0 after a terminal step); dones[t] cuts the
    accumulation at episode ends, whatever the reason.
    """
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(rewards[0])
    for t in reversed(range(rewards.shape[0])):
        delta = rewards[t] + gamma * boot_q[t] - q[t]
        last = delta + gamma * lam * (~dones[t]).to(rewards.dtype) * last
        adv[t] = last
    return adv


def baseline(cfg, buf):
    """(values, next-step values) GAE subtracts: V at the mean action, or Q of the taken one."""
    if cfg.baseline == 'taken_action':
        return buf['q'], buf['boot_q']
    return buf['v'], buf['boot_v']


def q_targets(cfg, buf, adv):
    """Regression targets of the critic: eq. 9's one-step target or the GAE (lambda) return
    (A_t + V(s_t) is a lambda-return that starts with a_t's reward: a target for Q(s_t, a_t))."""
    if cfg.q_target == 'td0':
        return buf['rewards'] + cfg.gamma * buf['boot_q']
    return adv + baseline(cfg, buf)[0]


def clipped_surrogate(ratio, adv, clip_eps):
    """-L^CLIP (a loss to minimize), eq. 8, averaged over all entries."""
    return -torch.min(ratio * adv, torch.clamp(ratio, 1 - clip_eps, 1 + clip_eps) * adv).mean()


def deterministic_pg_loss(mean, slope, inside=None):
    """A loss whose gradient moves each step's mean action up dQ/da (`slope`, the critic held
    fixed), the deterministic policy gradient (Silver et al. 2014) beside PPO's (ours,
    Config.dpg_coef). The slope is scaled to unit RMS over the minibatch, so the term's weight
    does not depend on the units of Q. `inside` (bool, the steps' shape) keeps the term to the
    steps whose ratio is still within PPO's clip range: unclipped, it moved the policy by a KL
    of 10-25 an update (results/README)."""
    slope = slope / (slope.pow(2).sum(-1).mean().sqrt() + 1e-8)
    if inside is not None:
        slope = slope * inside.unsqueeze(-1)
    return -(mean * slope).sum(-1).mean()


def masked_mse(pred, target):
    """Mean squared error over the finite entries of `target` (0 if there are none)."""
    valid = torch.isfinite(target)
    err = (pred - torch.nan_to_num(target)) ** 2 * valid
    return err.sum() / valid.sum().clamp_min(1)


def explained_variance(pred, target):
    var = target.var()
    return float('nan') if var == 0 else float(1 - (target - pred).var() / var)


def prepare(cfg, buf):
    """Adds advantages and Q targets to a (T, E) rollout and cuts it into sequences."""
    buf = dict(buf)
    values, boot_values = baseline(cfg, buf)
    buf['adv'] = gae(buf['rewards'], values, boot_values, buf['dones'], cfg.gamma, cfg.gae_lambda)
    buf['targets'] = q_targets(cfg, buf, buf['adv'])
    return to_sequences(buf, cfg.seq_len)


def cat_sequences(parts):
    """Joins several workers' sequence batches along the sequence axis."""
    out = {}
    for key in parts[0]:
        if key == 'state0':
            out[key] = tuple(torch.cat([p[key][k] for p in parts], 1) for k in range(4))
        else:
            out[key] = torch.cat([p[key] for p in parts], 1)
    return out


def update(agent, opt_actor, opt_critic, seqs, cfg, train_actor=True):
    """cfg.epochs passes over minibatches of whole sequences -> metrics dict. With
    train_actor=False only the critic learns (the actor's loss terms are left out). With
    cfg.target_kl > 0 the actor also stops, for the rest of the update, at the first minibatch
    whose KL to the rollout policy is above it; metrics['actor_steps'] is the fraction of
    minibatches that stepped the actor. Once the actor has stopped, its outputs over the rollout
    are computed once (Agent.fixed_actor) and the critic's minibatches read them, so they run
    neither the encoder nor its backward pass."""
    n_seq = seqs['obs'].shape[1]
    per_mb = cfg.minibatch_frames // cfg.seq_len
    if cfg.value_norm:
        agent.update_value_stats(seqs['targets'], VALUE_STATS_RATE)
    use_aux = cfg.aux_coef > 0 and train_actor
    use_dpg = cfg.dpg_coef > 0 and train_actor
    position = torch.tensor(POSITION_MASK, device=seqs['obs'].device)
    sums = {'policy_loss': 0.0, 'q_loss': 0.0, 'entropy': 0.0, 'approx_kl': 0.0, 'clip_frac': 0.0,
            'aux_loss': 0.0, 'dpg_loss': 0.0, 'actor_steps': 0.0}
    n_mb = 0
    actor_on = train_actor
    fixed = None          # Agent.fixed_actor's (features, logp, entropy), once the actor stops
    for _ in range(cfg.epochs):
        perm = torch.randperm(n_seq, device=seqs['obs'].device)
        for start in range(0, n_seq, per_mb):
            idx = perm[start:start + per_mb]
            # a stopped actor's minibatches read `fixed`, not the images
            mb = {k: v[:, idx] for k, v in seqs.items()
                  if k != 'state0' and (actor_on or k != 'obs')}
            (ah, ac, ch, cc) = (s[:, idx] for s in seqs['state0'])
            if actor_on:
                out = agent.evaluate(mb['obs'], mb['priv'], mb['actions'], mb['starts'], mb['masks'],
                                     ((ah, ac), (ch, cc)), aux=use_aux,
                                     prev_noise=mb.get('prev_noise'), slope=use_dpg)
                logp, entropy, q = out[:3]
            else:
                if fixed is None:
                    a0 = seqs['state0'][:2]
                    fixed = agent.fixed_actor(seqs['obs'], seqs['actions'], seqs['starts'],
                                              seqs['masks'], a0, seqs.get('prev_noise'))
                features, logp, entropy = (x[:, idx] for x in fixed)
                q, _ = agent.critic(features, mb['priv'], mb['actions'], mb['starts'], (ch, cc))
            logratio = logp - mb['logp']
            ratio = logratio.exp()
            approx_kl = ((ratio - 1) - logratio).mean().detach()
            if actor_on and cfg.target_kl > 0 and approx_kl.item() > cfg.target_kl:
                actor_on = False  # the policy has moved far enough from the one that acted
            adv = mb['adv']
            if cfg.norm_adv:
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
            policy_loss = clipped_surrogate(ratio, adv, cfg.clip_eps)
            # In the critic's normalized units (std 1 when value_norm is off).
            q_loss = (((q - mb['targets']) / agent.value_std) ** 2).mean()
            entropy = entropy.mean()
            loss = cfg.c1 * q_loss
            if actor_on:
                loss = loss + policy_loss - cfg.c2 * entropy
            aux_loss = torch.zeros(())
            if use_aux and actor_on:
                aux_loss = masked_mse(out[3], mb['aux'])
                loss = loss + cfg.aux_coef * aux_loss
            dpg_loss = torch.zeros(())
            if use_dpg and actor_on:
                mean, slope = out[-2:]
                inside = (ratio.detach() - 1).abs() <= cfg.clip_eps
                dpg_loss = deterministic_pg_loss(mean, slope * mb['masks'] * position, inside)
                loss = loss + cfg.dpg_coef * dpg_loss

            opt_actor.zero_grad(set_to_none=True)
            opt_critic.zero_grad(set_to_none=True)
            loss.backward()
            if cfg.max_grad_norm > 0:
                torch.nn.utils.clip_grad_norm_(agent.actor_parameters(), cfg.max_grad_norm)
                torch.nn.utils.clip_grad_norm_(agent.critic_parameters(), cfg.max_grad_norm)
            if actor_on:
                opt_actor.step()
            opt_critic.step()

            with torch.no_grad():
                sums['policy_loss'] += policy_loss.item()
                sums['q_loss'] += q_loss.item()
                sums['entropy'] += entropy.item()
                sums['aux_loss'] += aux_loss.item()
                sums['dpg_loss'] += dpg_loss.item()
                sums['approx_kl'] += approx_kl.item()
                sums['actor_steps'] += float(actor_on)
                sums['clip_frac'] += ((ratio - 1).abs() > cfg.clip_eps).float().mean().item()
            n_mb += 1
    if cfg.input_norm:
        # after the update: the next rollout and the next update both see these statistics
        agent.update_input_stats(seqs['obs'], seqs['priv'], VALUE_STATS_RATE)
    metrics = {k: v / max(n_mb, 1) for k, v in sums.items()}
    metrics['explained_variance'] = explained_variance(seqs['q'].flatten(), seqs['targets'].flatten())
    return metrics


def actor_group_rates(cfg):
    """The rate of each group of the actor's Adam: with cfg.encoder_lr the CNN is a group of
    its own, first."""
    return [cfg.actor_lr] if cfg.encoder_lr is None else [cfg.encoder_lr, cfg.actor_lr]


def make_optimizers(agent, cfg):
    """Adam for the actor (CNN, core, head, log sigma) and for the critic, at their own rates;
    with cfg.encoder_lr the CNN is a parameter group of the actor's Adam at that rate."""
    actor = agent.actor_parameters()
    groups = [actor]
    if cfg.encoder_lr is not None:
        encoder = {id(p) for p in agent.cnn.parameters()}
        groups = [[p for p in actor if id(p) in encoder], [p for p in actor if id(p) not in encoder]]
    actor_groups = [{'params': g, 'lr': lr} for g, lr in zip(groups, actor_group_rates(cfg))]
    # fused: one vectorized pass per step, 4x faster than the default on CPU, same arithmetic
    return (torch.optim.Adam(actor_groups, lr=cfg.actor_lr, eps=cfg.adam_eps, fused=True),
            torch.optim.Adam(agent.critic_parameters(), lr=cfg.critic_lr, eps=cfg.adam_eps, fused=True))


def set_learning_rates(opt_actor, opt_critic, cfg):
    """The config's rates on optimizers restored from a checkpoint, whose saved groups carry
    the rates they were trained at (a resumed run may change them)."""
    for group, lr in zip(opt_actor.param_groups, actor_group_rates(cfg), strict=True):
        group['lr'] = lr
    opt_critic.param_groups[0]['lr'] = cfg.critic_lr
