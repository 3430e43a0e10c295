"""Train the SPR policy: PPO (eqs. 7-10) with a curriculum, on one or N workers (eqs. 12-13).

    ros2 run rlp_policy_pkg train --curriculum sdc --frames 20000 --out runs/sdc
    python -m rlp_policy_pkg.train --curriculum sdc --workers 2 ...        # spawns 2 workers
    torchrun --nproc-per-node 2 -m rlp_policy_pkg.train --curriculum sdc ...
    ros2 run rlp_policy_pkg train --out runs/sdc --resume                 # continue exactly
    ros2 run rlp_policy_pkg train --out runs/sdc --resume --actor-lr 5e-6 # continue, annealed
    ros2 run rlp_policy_pkg train --init runs/imitation/best.pt ...       # PPO from an imitation actor

The command line: it builds the Config from --recipe and the flags, checks them against a
--resume or --init checkpoint, and runs trainer.run. Writes, under --out: config.json,
progress.csv and tb/ (TensorBoard; run_log.py) with the same columns every run, checkpoint.pt
every --ckpt-every iterations (atomically), at the end and on SIGTERM / Ctrl-C, and policy.pt
(the actor alone) at the end. A resumed run repeats an uninterrupted one bit for bit
(trainer.py says when).
"""
import argparse
import dataclasses
import json
import os
import signal
import sys
import threading

import torch
from rlp_sim_pkg.patterns import parse_list

from . import checkpoint as ckpt_io
from . import cli_common as cli
from .config import CURRICULA, ENCODERS, NETWORKS, RECIPES, REWARDS, recipe
from .distributed import Comm, launch_local
from .run_log import RunLog
from .trainer import Trainer, run


# Config fields settable from the command line (dest -> Config field).
OVERRIDES = {'curriculum': 'curriculum', 'frames': 'total_frames', 'envs_per_worker': 'envs_per_worker',
             'seed': 'seed', 'network': 'network', 'encoder': 'encoder', 'hidden': 'hidden',
             'rollout_frames': 'rollout_frames', 'minibatch_frames': 'minibatch_frames',
             'seq_len': 'seq_len', 'epochs': 'epochs', 'ckpt_every': 'ckpt_every',
             'max_steps': 'max_steps', 'precision': 'precision', 'value_norm': 'value_norm',
             'critic': 'critic', 'baseline': 'baseline', 'reward': 'reward', 'sdc_gain': 'sdc_gain',
             'aux_coef': 'aux_coef',
             'q_target': 'q_target', 'actor_lr': 'actor_lr', 'critic_lr': 'critic_lr',
             'actor_frozen_frames': 'actor_frozen_frames', 'init_log_std': 'init_log_std', 'c2': 'c2',
             'gae_lambda': 'gae_lambda', 'tau_init': 'tau_init',
             'input_norm': 'input_norm', 'critic_trains_encoder': 'critic_trains_encoder',
             'encoder_lr': 'encoder_lr', 'noise_correlation': 'noise_correlation',
             'dpg_coef': 'dpg_coef', 'critic_next_pixel': 'critic_next_pixel',
             'laser_crop': 'laser_crop', 'target_kl': 'target_kl'}
# ...of which a resumed run may change these (the rest must match the checkpoint). The rates,
# c2 and target_kl anneal a run: its critic and Adam's moments carry on, only the steps change;
# sdc_gain changes what SDC pays for its tau from then on; init_log_std forks it at a new sigma.
RESUME_MAY_CHANGE = ('total_frames', 'ckpt_every', 'precision', 'actor_lr', 'critic_lr',
                     'encoder_lr', 'c2', 'target_kl', 'sdc_gain', 'init_log_std')
# What shapes the actor: --init takes these from its checkpoint.
ACTOR_FIELDS = ('network', 'encoder', 'keypoints', 'hidden', 'laser_crop')


def build_parser():
    p = argparse.ArgumentParser(prog='train', description=__doc__.split('\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--recipe', default='paper', choices=sorted(RECIPES),
                   help='base configuration (paper: section IV-A of the paper)')
    p.add_argument('--curriculum', choices=CURRICULA, type=str.lower, help='default sdc')
    p.add_argument('--frames', type=int, help='total training frames T (default 1e7)')
    p.add_argument('--workers', type=int, help='worker processes N (under torchrun: WORLD_SIZE)')
    p.add_argument('--envs-per-worker', type=int, help='environments per worker (default 32)')
    p.add_argument('--seed', type=int, help='default 0')
    p.add_argument('--network', choices=NETWORKS, help='lstm (paper), fc, lstm2, lstm3')
    p.add_argument('--encoder', choices=ENCODERS, help='conv (paper) or keypoints (ours)')
    p.add_argument('--hidden', type=int, help='actor / critic core width (default 64)')
    p.add_argument('--rollout-frames', type=int, help='M, all workers together (default 4096)')
    p.add_argument('--minibatch-frames', type=int, help='default 256')
    p.add_argument('--seq-len', type=int, help='training sequence length (default 32)')
    p.add_argument('--epochs', type=int, help='PPO epochs (default 5)')
    p.add_argument('--ckpt-every', type=int, help='iterations between checkpoints (default 10)')
    p.add_argument('--keep-every', type=int, default=0, metavar='FRAMES',
                   help="also keep the actor every FRAMES frames in OUT/snapshots/ (default 0: don't)")
    p.add_argument('--max-steps', type=int, help='frames an episode (default 256)')
    p.add_argument('--value-norm', action=argparse.BooleanOptionalAction,
                   help='critic targets in running-statistics units (PopArt; default off)')
    p.add_argument('--reward', choices=REWARDS,
                   help="the SPR reward's terms: pr_cb_ms (paper, default), pr_cb or pr (Fig. 16)")
    p.add_argument('--sdc-gain', type=float, metavar='G',
                   help="SDC's reward factor 1 - exp(-G tau) (eq. 24: 20, the default); a "
                        "smaller G pays more for harder scenes (ours; may change at a resume)")
    p.add_argument('--aux-coef', type=float,
                   help='weight of the auxiliary loss on where the laser and the next pattern '
                        'pixel are (ours; default 0)')
    p.add_argument('--dpg-coef', type=float,
                   help="weight of a deterministic policy gradient beside PPO's: the mean action "
                        "moves up the Q critic's dQ/da (ours; default 0)")
    p.add_argument('--target-kl', type=float, metavar='KL',
                   help="stop the actor's epochs of an update once a minibatch's approximate KL "
                        "to the rollout policy exceeds KL; the critic keeps its epochs "
                        "(ours; default 0: off, every epoch as the paper)")
    p.add_argument('--critic-next-pixel', action=argparse.BooleanOptionalAction,
                   help="the critic's privileged state also holds where the laser and the nearest "
                        "remaining pattern pixel are (ours; default off)")
    p.add_argument('--critic', choices=('q', 'v'), help="q: Q(o, s, a) as in the paper (default); v: V(o, s)")
    p.add_argument('--baseline', choices=('mean_action', 'taken_action'),
                   help="the advantage's baseline: Q at the mean action (default) or Q of the taken one")
    p.add_argument('--q-target', choices=('td0', 'lambda'), help='td0: eq. 9 (default); lambda: GAE return')
    p.add_argument('--actor-lr', type=float, help='default 5e-5 (paper)')
    p.add_argument('--encoder-lr', type=float, help="the encoder's own rate (default: --actor-lr; ours)")
    p.add_argument('--gae-lambda', type=float, help='GAE lambda (default 0.95, ours)')
    p.add_argument('--input-norm', action=argparse.BooleanOptionalAction,
                   help="standardize the encoder's features and the critic's state by running "
                        "statistics (ours; default off)")
    p.add_argument('--critic-trains-encoder', action=argparse.BooleanOptionalAction,
                   help="the critic's loss also trains the encoder, at the actor's rate "
                        "(ours; default off: the critic reads detached features)")
    p.add_argument('--laser-crop', type=int, metavar='PX',
                   help='a PX x PX window of I_reduce centred on the laser dot, read by a small CNN '
                        'beside the encoder (ours; default 0: off, as the paper)')
    p.add_argument('--tau-init', type=float,
                   help='SDC: the randomization level the tau head starts at (default 0.5, ours)')
    p.add_argument('--c2', type=float, help='weight of the entropy bonus (default 0.01, paper)')
    p.add_argument('--init-log-std', type=float,
                   help="log sigma of the actions at the start (default 0; with --init it replaces the checkpoint's; "
                        "with --resume, a value other than the run's last one sets sigma there: a fork)")
    p.add_argument('--noise-correlation', type=float, metavar='RHO',
                   help='AR(1) correlation of the exploration noise on the position deltas, '
                        'frame to frame (ours; default 0: white noise, as the paper)')
    p.add_argument('--actor-frozen-frames', type=int,
                   help='frames during which only the critic learns (default 0; for --init)')
    p.add_argument('--critic-lr', type=float, help='default 1e-3 (paper)')
    p.add_argument('--precision', choices=('auto', 'bf16', 'fp32'),
                   help='bf16: encoder and input projections in bfloat16 (default auto: where fast)')
    p.add_argument('--patterns', help='comma-separated names, groups, superformula specs or PNG paths '
                                      '(default: the learned set)')
    p.add_argument('--out', default=None, help='output directory (default runs/<curriculum>_s<seed>)')
    p.add_argument('--resume', nargs='?', const='auto', default=None, metavar='CHECKPOINT',
                   help='continue from CHECKPOINT (default: OUT/checkpoint.pt); only --frames, '
                        '--ckpt-every, --precision, the rates, --c2 and --target-kl may differ '
                        'from its run')
    p.add_argument('--init', metavar='CHECKPOINT',
                   help="start the actor from this checkpoint's actor (e.g. an imitation "
                        'policy.pt); its network, encoder and width are used, the critic starts fresh')
    p.add_argument('--device', default='auto', choices=('auto', 'cpu', 'cuda'))
    p.add_argument('--threads', type=int, default=0, help='torch threads of the root\'s update (default: one per worker; rollouts always use 1)')
    p.add_argument('--env', default='spr', choices=('spr', 'toy'),
                   help='spr: the SPR environment; toy: a tiny stand-in for smoke tests')
    p.add_argument('--no-tensorboard', action='store_true')
    p.add_argument('--quiet', action='store_true', help='no progress bar or per-iteration lines')
    return p


def fail(msg):
    return cli.fail('train', msg)


def config_from_args(args):
    overrides = {field: getattr(args, dest) for dest, field in OVERRIDES.items()
                 if getattr(args, dest) is not None}
    return recipe(args.recipe, **overrides), overrides


def with_init(cfg, overrides, path):
    """--init: its checkpoint, and cfg with the shape of its actor (ACTOR_FIELDS)."""
    init = ckpt_io.load(path)
    for field in ACTOR_FIELDS:
        theirs = getattr(init['config'], field)
        if field in overrides and overrides[field] != theirs:
            raise ValueError(f'--init {path} has {field}={theirs!r}, this run asks for '
                             f'{overrides[field]!r}')
    return init, dataclasses.replace(cfg, **{f: getattr(init['config'], f) for f in ACTOR_FIELDS})


def with_resume(overrides, path):
    """--resume: its checkpoint, and its config with what a resumed run may change."""
    ckpt = ckpt_io.load(path, kind='train')
    saved = ckpt['config']
    for field, value in overrides.items():
        if field not in RESUME_MAY_CHANGE and getattr(saved, field) != value:
            raise ValueError(f'checkpoint {path} was trained with {field}={getattr(saved, field)!r}, '
                             f'this run asks for {value!r}')
    if 'encoder_lr' in overrides and (overrides['encoder_lr'] is None) != (saved.encoder_lr is None):
        # the CNN is its own Adam group only with an encoder rate: the groups must match
        raise ValueError(f'checkpoint {path} was trained with encoder_lr={saved.encoder_lr!r}; a '
                         f'resumed run may change the encoder rate but not add or drop it')
    return ckpt, dataclasses.replace(saved, **{f: v for f, v in overrides.items()
                                               if f in RESUME_MAY_CHANGE})


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    under_torchrun = 'RANK' in os.environ and 'WORLD_SIZE' in os.environ
    if not under_torchrun and (args.workers or 1) > 1:
        return launch_local('rlp_policy_pkg.train', argv, args.workers)
    world = int(os.environ.get('WORLD_SIZE', 1))
    if args.workers and args.workers != world:
        return fail(f'--workers {args.workers} but WORLD_SIZE is {world}')
    local_rank = int(os.environ.get('LOCAL_RANK', 0))
    try:
        cfg, overrides = config_from_args(args)
        cfg.validate(world)
        if cfg.total_frames < cfg.rollout_frames:
            raise ValueError(f'--frames {cfg.total_frames} is less than one rollout '
                             f'({cfg.rollout_frames} frames): nothing would be trained')
        if args.keep_every < 0:
            raise ValueError(f'--keep-every must be >= 0 frames, got {args.keep_every}')
        patterns = parse_list(args.patterns) if args.patterns else None
        device = cli.resolve_device(args.device, local_rank)
    except ValueError as exc:
        return fail(str(exc))
    out = args.out or os.path.join('runs', f'{cfg.curriculum}_s{cfg.seed}')

    init = ckpt = resume_path = fork_log_std = None
    try:
        if args.init:
            if args.resume is not None:
                raise ValueError('give --init or --resume, not both (a resumed run has its own weights)')
            init, cfg = with_init(cfg, overrides, args.init)
        if args.resume is not None:
            resume_path = os.path.join(out, 'checkpoint.pt') if args.resume == 'auto' else args.resume
            ckpt, cfg = with_resume(overrides, resume_path)
            # the config records a fork's sigma, so resuming the fork with the same flags goes on
            if overrides.get('init_log_std', ckpt['config'].init_log_std) != ckpt['config'].init_log_std:
                fork_log_std = overrides['init_log_std']
    except (ValueError, ckpt_io.CheckpointError) as exc:
        return fail(str(exc))

    comm = Comm.from_env(device)
    # Rollouts run on one thread per worker. Only the root updates, while the other workers
    # wait for its parameters, so by default the update takes one thread per worker (2 workers
    # on 2 cores: 315 -> 416 frames/s). A lone worker keeps one thread: a second OpenMP thread
    # that must wait for a core busy with something else makes the update several times slower.
    threads = args.threads or min(comm.world, os.cpu_count() or 1)
    torch.set_num_threads(threads)
    stop = threading.Event()

    def on_signal(signum, frame):
        if stop.is_set() and signum == signal.SIGINT:
            raise KeyboardInterrupt
        stop.set()
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGTERM, signal.SIGINT)}

    log = None
    try:
        trainer = Trainer(cfg, comm, device, env_kind=args.env, patterns=patterns, stop=stop,
                          threads=threads)
        if ckpt is not None:
            trainer.load(ckpt, resume_path)
            ckpt = None
        if fork_log_std is not None:
            trainer.set_log_std(fork_log_std)
        if init is not None:
            trainer.init_actor(init, args.init, log_std=overrides.get('init_log_std'))
        if comm.is_root:
            os.makedirs(out, exist_ok=True)
            with open(os.path.join(out, 'config.json'), 'w') as f:
                json.dump({'config': cfg.to_dict(), 'argv': argv, 'world': world,
                           'device': str(device), 'recipe': args.recipe}, f, indent=2)
            log = RunLog(out, trainer.iteration if resume_path else None,
                         tensorboard=not args.no_tensorboard)
        code = run(trainer, out, log, args.quiet, keep_every=args.keep_every)
    except ckpt_io.CheckpointError as exc:
        return fail(str(exc))
    finally:
        if log is not None:
            log.close()
        comm.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code


if __name__ == '__main__':
    sys.exit(main())
