"""What the actor's core hands its mean head: its size, how saturated it is, and the means it makes.

    python results/actor_core_probe.py results/comparison/runs/cmp_fc/policy.pt results/comparison/runs/cmp_sdc/policy.pt

Issue 15's FC actor moves the dot about twice as fast as the single-layer LSTM under the same
recipe. The mean action is mu = W h + b, with h the core's output: an LSTM's h = o * tanh(c)
lies in (-1, 1) a unit, an FC core's ReLU output is unbounded. For each actor (20 scenes at
tau = 1, mean actions, the first 60 frames, as action_speed_probe.py's seed) this measures the
length of h, the share of an LSTM's units within 0.01 of +-1 (saturated: a unit there passes
almost no gradient back into the core), the length of W's rows for the two moves that turn the
dot (dy, dz), and the mean |mu| of those two: how far the head has had to grow to make the
speed the actor has.
"""
import argparse

import numpy as np
import torch

from rlp_policy_pkg.checkpoint import load_actor
from rlp_policy_pkg.vector_env import SPRVectorEnv

SCENES, FRAMES, SEED = 20, 60, 5
TURNS = slice(1, 3)          # dy, dz: the action components that move the dot (servo.py)


def core_stats(path, scenes=SCENES, frames=FRAMES):
    """{'network', 'h_norm', 'saturated', 'w_rows', 'mu_turn'} of the actor in checkpoint `path`."""
    actor = load_actor(path)
    head = actor.agent.mu_head
    seen = []
    hook = head.register_forward_hook(
        lambda module, inputs, output: seen.append((inputs[0].detach().flatten(0, -2),
                                                    output.detach().flatten(0, -2))))
    env = SPRVectorEnv(scenes, tau=1.0, seed=SEED)
    try:
        obs, info = env.reset(seed=SEED)
        actor.reset(scenes)
        for _ in range(frames):
            action = actor.act(obs, info, starts=info['episode_start'])
            obs, _, _, _, info = env.step(np.asarray(action, np.float32))
    finally:
        hook.remove()
        env.close()
    h = torch.cat([s[0] for s in seen]).float()
    mu = torch.cat([s[1] for s in seen]).float()
    return {'network': actor.agent.network, 'h_norm': h.norm(dim=1).mean().item(),
            # an FC core's ReLU has no bound to saturate at
            'saturated': (h.abs() > 0.99).float().mean().item() if actor.agent.network != 'fc' else float('nan'),
            'w_rows': head.weight.detach()[TURNS].norm(dim=1).mean().item(),
            'mu_turn': mu[:, TURNS].abs().mean().item()}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('policies', nargs='+', help='checkpoint or policy.pt paths')
    args = p.parse_args()
    print('| actor | core | mean \\|h\\| | units at +-1 | \\|W row\\| (dy, dz) | mean \\|mu\\| (dy, dz) |')
    print('| --- | --- | --- | --- | --- | --- |')
    for path in args.policies:
        s = core_stats(path)
        saturated = '—' if np.isnan(s['saturated']) else f"{s['saturated']:.0%}"
        print(f"| `{path}` | {s['network']} | {s['h_norm']:.2f} | {saturated} | "
              f"{s['w_rows']:.2f} | {s['mu_turn']:.2f} |", flush=True)


if __name__ == '__main__':
    main()
