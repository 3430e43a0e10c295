"""Training frames/s of the from-scratch recipe late in a run: fixed epochs against --target-kl.

With --target-kl the actor stops for the rest of an update once its KL to the rollout policy
passes the target, and the critic's remaining minibatches read the stopped actor's outputs,
computed once (ppo.update). How much that saves depends on how soon the actor stops, which
depends on how far training has gone: early on, the KL stays under the target and nothing
changes. So both set-ups resume the committed checkpoint of the from-scratch crop run
(results/training/ppo_sdc_keypoints_cte_c2_0_dpg0.3_crop24, 1.13 M frames, sigma 0.35) with
its own flags and train a few iterations; the first is left out as warm-up. The fixed-epoch
set-up is the baseline of the same run. --target-kl changes the algorithm, not only its speed:
results/README.md says what it does to learning. --quick measures one iteration of each
(about a minute: a rollout of the checkpoint's 4,096 frames cannot be made shorter).
"""
import csv
import json
import os
import pathlib
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _common import parser, report  # noqa: E402

RUN = pathlib.Path(__file__).resolve().parents[1] / 'results' / 'training' / \
    'ppo_sdc_keypoints_cte_c2_0_dpg0.3_crop24'
DROP = {'--frames': 1, '--out': 1, '--threads': 1, '--ckpt-every': 1, '--keep-every': 1,
        '--resume': 0, '--quiet': 0, '--no-tensorboard': 0}


def run_flags():
    """The run's own training flags, without where it wrote and for how long."""
    argv, flags, i = json.loads((RUN / 'config.json').read_text())['argv'], [], 0
    while i < len(argv):
        if argv[i] in DROP:
            i += 1 + DROP[argv[i]]
        else:
            flags.append(argv[i])
            i += 1
    return flags


def resumed(extra, iterations, threads, start_frames, rollout_frames):
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, '-m', 'rlp_policy_pkg.train', *run_flags(), *extra,
               '--resume', str(RUN / 'checkpoint.pt'), '--out', out,
               '--frames', str(start_frames + (iterations + 1) * rollout_frames),
               '--threads', str(threads), '--ckpt-every', '1000', '--keep-every', '0',
               '--no-tensorboard', '--quiet']
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(out, 'progress.csv'), newline='') as f:
            rows = [r for r in csv.DictReader(f) if int(r['frames']) > start_frames][1:]
    mean = lambda k: sum(float(r[k]) for r in rows) / len(rows)   # noqa: E731
    wall = sum(rollout_frames / float(r['fps']) for r in rows)
    return {'setup': f"{' '.join(extra) or 'fixed epochs'}, {threads} thread(s)",
            'iterations': len(rows), 'frames_per_s': len(rows) * rollout_frames / wall,
            'update_s_per_iteration': mean('update_time'),
            'rollout_s_per_iteration': mean('env_time') + mean('inference_time'),
            'actor_steps': mean('actor_steps'), 'approx_kl': mean('approx_kl')}


def main():
    p = parser(__doc__.split('\n')[0])
    p.add_argument('--target-kl', type=float, default=0.05)
    args = p.parse_args()
    from rlp_policy_pkg import checkpoint
    ckpt = checkpoint.load(RUN / 'checkpoint.pt', kind='train')
    start, rollout = int(ckpt['counters']['frames']), ckpt['config'].rollout_frames
    cores = len(os.sched_getaffinity(0))
    iterations = 1 if args.quick else 4
    runs = [resumed(extra, iterations, cores, start, rollout)
            for extra in ([], ['--target-kl', str(args.target_kl)])]
    for r in runs:
        print(f"{r['setup']}: {r['frames_per_s']:.0f} frames/s, update {r['update_s_per_iteration']:.1f} s "
              f"+ rollout {r['rollout_s_per_iteration']:.1f} s an iteration, actor steps "
              f"{r['actor_steps']:.2f}, KL {r['approx_kl']:.3f}")
    base, kl = runs
    ratio = kl['frames_per_s'] / base['frames_per_s']
    report('kl_stop_throughput', {'runs': runs, 'speedup': ratio, 'start_frames': start,
                                  'cores': cores, 'quick': args.quick,
                                  'load_average': os.getloadavg()},
           f"{kl['frames_per_s']:.0f}", 'frames/s',
           f"--target-kl {args.target_kl}: {ratio:.2f}x the fixed epochs' {base['frames_per_s']:.0f} "
           f"in the same run, resumed at {start} frames, {cores} cores")


if __name__ == '__main__':
    main()
