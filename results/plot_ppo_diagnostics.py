"""The PPO runs' critic and policy diagnostics per iteration, beside each other (issue 14).

    python results/plot_ppo_diagnostics.py results/training/ppo_*/progress.csv \
        --out results/training/figures_ppo/diagnostics.png [--return] [--tau] [--max-frames N] \
        [--skip-restarts] [--smooth K]

`--skip-restarts` leaves out the iterations the log marks `restarted` (they hold only the
episodes a checkpoint's restart cut short: the spikes to 1.0 of the remaining ratio).
`--smooth K` plots each panel's trailing mean over K iterations (long runs are unreadable raw).
A log named other than progress.csv is labelled with its folder and its name
(`ppo_ere_long/progress_kl01`), so two logs of one folder can be told apart.
"""
import argparse
import csv
import os

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from frames_to_reach import without_restarts  # noqa: E402
from training_log import trailing_mean  # noqa: E402

PANELS = (('remaining_gt', 'training remaining ratio'),
          ('explained_variance', 'explained variance of Q'), ('approx_kl', 'approx. KL per update'),
          ('action_std', 'action sigma'), ('episode_length', 'episode length (frames)'))


def log_label(path):
    folder = os.path.basename(os.path.dirname(os.path.abspath(path)))
    stem = os.path.splitext(os.path.basename(path))[0]
    return folder if stem == 'progress' else f'{folder}/{stem}'


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('logs', nargs='+')
    p.add_argument('--out', required=True)
    p.add_argument('--return', dest='with_return', action='store_true',
                   help="add a panel of the episodes' return (the toy env's measure)")
    p.add_argument('--tau', action='store_true', help="add a panel of the tau SDC's policy chose")
    p.add_argument('--max-frames', type=int, default=None,
                   help='plot each run up to this many frames (default: all)')
    p.add_argument('--skip-restarts', action='store_true',
                   help="leave out the iterations that began with an episode restart")
    p.add_argument('--smooth', type=int, default=1, metavar='K',
                   help='plot the trailing mean over K iterations (default 1: raw)')
    args = p.parse_args()
    panels = PANELS + ((('episode_reward', 'episode return'),) if args.with_return else ())
    panels += (('tau_chosen', 'tau chosen (SDC)'),) if args.tau else ()
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.2 * len(panels)), sharex=True)
    for path in args.logs:
        with open(path, newline='') as f:
            rows = [r for r in csv.DictReader(f)
                    if args.max_frames is None or int(r['frames']) <= args.max_frames]
        if args.skip_restarts:
            rows = without_restarts(path, rows)
        frames = [int(r['frames']) for r in rows]
        label = log_label(path)
        for ax, (key, _) in zip(axes, panels):
            ax.plot(frames, trailing_mean([float(r[key]) for r in rows], args.smooth),
                    label=label, linewidth=1)
    for ax, (_, title) in zip(axes, panels):
        ax.set_ylabel(title, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel('training frames')
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f'wrote {args.out}')


if __name__ == '__main__':
    main()
