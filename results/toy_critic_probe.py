"""Can the critic learn? Explained variance on each new rollout of the toy env (issue 14).

The toy env's dot-to-square task at tau = 1 (no random ends). With --critic-only the actor is
frozen (the policy stays the random one at init), so what is measured is the critic alone;
without it, PPO trains both and the script also prints the remaining distance.

    python results/toy_critic_probe.py --critic-only --iterations 16 [--input-norm]
    python results/toy_critic_probe.py --iterations 24 --input-norm --actor-lr 5e-5
"""
import argparse

from rlp_policy_pkg.config import recipe
from rlp_policy_pkg.toy_env import ToyVectorEnv
from rlp_policy_pkg.trainer import Trainer


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--iterations', type=int, default=16)
    p.add_argument('--critic-only', action='store_true', help='freeze the actor')
    p.add_argument('--input-norm', action='store_true')
    p.add_argument('--critic', default='v', choices=('q', 'v'))
    p.add_argument('--actor-lr', type=float, default=3e-4)
    p.add_argument('--seed', type=int, default=0)
    args = p.parse_args()
    cfg = recipe('paper', curriculum='ere', value_norm=True, input_norm=args.input_norm,
                 critic=args.critic, q_target='lambda' if args.critic == 'v' else 'td0',
                 actor_lr=args.actor_lr, seed=args.seed,
                 actor_frozen_frames=10 ** 12 if args.critic_only else 0)
    env = ToyVectorEnv(cfg.envs_per_worker, tau=1.0, seed=cfg.seed, max_steps=cfg.max_steps, end_prob=0.0)
    trainer = Trainer(cfg, env=env, threads=2)
    for _ in range(args.iterations):
        m = trainer.train_iteration()
        print(f"frames {m['frames']:7d}  EV {m['explained_variance']:5.2f}  "
              f"remaining {m['remaining_gt']:.3f}  return {m['episode_reward']:5.1f}", flush=True)


if __name__ == '__main__':
    main()
