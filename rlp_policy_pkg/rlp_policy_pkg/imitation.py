"""DAgger imitation of the servo baseline into the paper's actor (CNN + LSTM), for SDC.

    ros2 run rlp_policy_pkg imitate --out runs/imitation --minutes 40
    python -m rlp_policy_pkg.imitation --out runs/imitation --resume          # continue from OUT/imitation_state.pt

Why: PPO from scratch (the paper's recipe) needs ~1e7 frames; this machine trains ~300 frames/s.
The servo baseline (servo.py) traces well without training, from the same observation the
actor gets (I_reduce, no privileged state), so its actions are a teacher the actor can copy.

Recipe (each round writes a checkpoint, so a stop loses at most one round):
  round 0   servo trajectories from SPRVectorEnv in SDC mode (tau_mode='policy'): each episode
            starts with the blank tau step, whose tau action the collector draws (per episode:
            tau = 0 with prob. p0, tau = 1 with prob. p1, else uniform in [0, 1]), so the actor
            learns at every level, tau = 0 and tau = 1 included.
  training  regression of the actor's mean mu on the servo's position actions (dx, dy, dz),
            squared error in units of the +-4 action box, on whole env streams cut into
            truncated-BPTT chunks of `seq_len` frames in time order (the LSTM state is carried
            from chunk to chunk, detached, and zeroed where an episode starts); on tau steps only
            the tau logit is regressed, to logit(tau_target) (the SDC level the policy asks for).
  DAgger    round r >= 1: the behaviour is beta_r * servo + (1 - beta_r) * policy (positions;
            the servo's own probing frames are executed as the servo wants them, so its Jacobian
            is measured right, and its Broyden update sees the executed move), every visited
            state is labelled with the servo's action, added to the data set, and the actor is
            trained further on the aggregate.

This module is the command line; dagger.py collects and runs the rounds,
imitation_training.py regresses, checks and packs the actor. Writes under --out: imitation.csv (frames collected, round, losses, held-out evaluation; with
the columns frames, episode_reward, remaining, tau that evaluate --training-log plots),
policy.pt (the latest actor, 'policy' checkpoint of checkpoint.py, config curriculum 'sdc' so
evaluation and policy_node feed it the tau step first), policy_round<r>.pt, best.pt (lowest
held-out remaining ratio so far) and imitation_state.pt (for --resume: network, optimizer,
round, counters; the data set is collected again).
"""
import argparse
import csv
import json
import math
import os
import sys
import time

import numpy as np
import torch

from rlp_sim_pkg.patterns import LEARNED

from . import checkpoint as ckpt_io
from . import dagger
from .cli_common import fail, resolve_device
from .config import ENCODERS
from .imitation_training import policy_payload, sdc_config
from .networks import Agent, layer_init
from .servo import Servo
from .vector_env import SPRVectorEnv


def build_parser():
    p = argparse.ArgumentParser(prog='imitate', description=__doc__.split('\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--out', default='runs/imitation')
    p.add_argument('--minutes', type=float, default=40.0, help='wall-time budget (default 40)')
    p.add_argument('--rounds', type=int, default=6, help='DAgger rounds after round 0 (default 6)')
    p.add_argument('--num-envs', type=int, default=32, help='envs collecting in parallel')
    p.add_argument('--steps', type=int, default=512, help='steps per env per collected block')
    p.add_argument('--blocks0', type=int, default=4, help='servo blocks of round 0 (default 4)')
    p.add_argument('--blocks', type=int, default=1, help='blocks per DAgger round (default 1)')
    p.add_argument('--updates0', type=int, default=600, help='updates after round 0')
    p.add_argument('--updates', type=int, default=300, help='updates per DAgger round')
    p.add_argument('--beta0', type=float, default=0.5, help='beta of round 1; halves each round')
    p.add_argument('--seq-len', type=int, default=16)
    p.add_argument('--streams', type=int, default=32, help='env streams per minibatch')
    p.add_argument('--lr', type=float, default=7e-4)
    p.add_argument('--hidden', type=int, default=128)
    p.add_argument('--encoder', choices=ENCODERS, default='conv',
                   help="actor encoder: conv (the paper's) or keypoints (spatial softmax)")
    p.add_argument('--laser-crop', type=int, default=0, metavar='PX',
                   help='a PX x PX window of I_reduce centred on the laser dot beside the encoder '
                        '(train --laser-crop; default 0: off)')
    p.add_argument('--init', metavar='CHECKPOINT',
                   help="start from this actor (its encoder, width and keypoints; with "
                        "--laser-crop, a crop-less actor is widened: it acts as before until "
                        "the crop's weights move)")
    p.add_argument('--tau-target', type=float, default=0.9, help='SDC level the policy asks for')
    p.add_argument('--p0', type=float, default=0.25, help='share of collected episodes at tau = 0')
    p.add_argument('--p1', type=float, default=0.25, help='share at tau = 1 (the rest: uniform)')
    p.add_argument('--fixed-patterns', action='store_true',
                   help='every block: env i starts with learned pattern i (num-envs = 15)')
    p.add_argument('--head-gain', type=float, default=0.0,
                   help='re-initialize the mean head with this orthogonal gain (0: keep 0.01)')
    p.add_argument('--grad-clip', type=float, default=1.0, help='gradient norm clip, 0: none')
    p.add_argument('--max-dataset-frames', type=int, default=130_000)
    p.add_argument('--eval-episodes', type=int, default=2, help='held-out episodes per pattern')
    p.add_argument('--renderer', default='fast', choices=('fast', 'pybullet'),
                   help="collection renderer: fast (default), or pybullet, sim_node's camera "
                        '(~40x slower; the held-out check stays on fast)')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--device', default='auto', choices=('auto', 'cpu', 'cuda'),
                   help='auto: CUDA where available, else CPU')
    p.add_argument('--resume', action='store_true', help='continue from OUT/imitation_state.pt')
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    t_start = time.time()
    deadline = t_start + 60.0 * args.minutes
    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    torch.manual_seed(args.seed)
    try:
        device = resolve_device(args.device)
    except ValueError as exc:
        return fail('imitate', str(exc))
    try:
        shape = {'hidden': args.hidden, 'encoder': args.encoder}
        init = ckpt_io.load(args.init) if args.init else None
        if init:
            saved = init['config']
            shape = {'hidden': saved.hidden, 'encoder': saved.encoder, 'keypoints': saved.keypoints}
        cfg = sdc_config(seed=args.seed, laser_crop=args.laser_crop, **shape)
        agent = Agent(cfg)
        if init:
            ckpt_io.load_actor_into(agent, args.init, init)
    except (ValueError, ckpt_io.CheckpointError) as exc:
        return fail('imitate', str(exc))
    if args.head_gain and not args.init:   # PPO's 0.01 head gain starves the CNN of gradient in BC
        layer_init(agent.mu_head, args.head_gain)
    agent.to(device)
    crop = f', laser crop {cfg.laser_crop} px' if cfg.laser_crop else ''
    print(f'imitate: {cfg.encoder} encoder{crop}, hidden {cfg.hidden}, on {device}', flush=True)
    opt = torch.optim.Adam(agent.actor_parameters(), lr=args.lr)
    counters = {'round': -1, 'frames': 0, 'updates': 0, 'sample_frames': 0, 'wall_time': 0.0}
    best = math.inf
    state_path = os.path.join(args.out, 'imitation_state.pt')
    if args.resume and os.path.isfile(state_path):
        st = torch.load(state_path, map_location='cpu', weights_only=True)
        agent.load_state_dict(st['model'])
        opt.load_state_dict(st['optim'])
        counters = dict(st['counters'])
        best = float(st.get('best', math.inf))
        rng = np.random.default_rng([args.seed, counters['round'] + 1])
        print(f"resumed after round {counters['round']}", flush=True)
    with open(os.path.join(args.out, 'args.json'), 'w') as f:
        json.dump({'argv': sys.argv, 'args': vars(args), 'config': cfg.to_dict()}, f, indent=2)

    log_path = os.path.join(args.out, 'imitation.csv')
    new_log = not os.path.isfile(log_path)
    log_file = open(log_path, 'a', newline='')
    log = csv.DictWriter(log_file, dagger.LOG_COLUMNS)
    if new_log:
        log.writeheader()

    env = SPRVectorEnv(args.num_envs, patterns=LEARNED, tau_mode='policy',
                       seed=args.seed * 1000 + counters['round'] + 1, renderer=args.renderer)
    servo = Servo()
    data = dagger.Dataset(args.max_dataset_frames)
    for row, seconds in dagger.rounds(agent, opt, env, servo, data, args, counters, rng, device,
                                      t_start, deadline):
        log.writerow(row)
        log_file.flush()
        r = row['round']
        payload = policy_payload(agent, cfg, counters)
        ckpt_io.save(os.path.join(args.out, f'policy_round{r}.pt'), payload)
        ckpt_io.save(os.path.join(args.out, 'policy.pt'), payload)
        if row['remaining'] < best:
            best = row['remaining']
            ckpt_io.save(os.path.join(args.out, 'best.pt'), payload)
        ckpt_io.save(state_path, {'model': agent.state_dict(), 'optim': opt.state_dict(),
                                  'counters': counters, 'best': best})
        print(f"round {r}: beta {row['beta']:.3f} frames {counters['frames']} data {data.frames} "
              f"updates {counters['updates']} loss {row['train_loss']:.4f} "
              f"collect {seconds['collect']:.0f}s train {seconds['train']:.0f}s "
              f"eval {seconds['eval']:.0f}s | "
              f"held-out remaining_gt tau0 {row['remaining_gt_tau0']:.4f} "
              f"tau1 {row['remaining_gt_tau1']:.4f} "
              f"(servo collect {row['collect_remaining_gt']:.4f}) tau {row['tau']:.2f} "
              f"wall {counters['wall_time']:.0f}s", flush=True)
    log_file.close()
    env.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
