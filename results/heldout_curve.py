"""Held-out learning curves: a run's kept checkpoints evaluated at tau = 1 on scenes it never saw.

    python results/heldout_curve.py RUN_DIR [RUN_DIR ...] --out results/training/figures_ppo/heldout.png

Each RUN_DIR/snapshots/*.pt (`train --keep-every FRAMES` keeps them) is evaluated with the
evaluation CLI (mean actions, tau = 1, `--episodes` per pattern, scene seeds from --seed: a
stream the training envs do not draw from) on the learned and the unlearned patterns. The
numbers go to RUN_DIR/heldout.csv, one row a snapshot (with the dot's mean speed on the learned
patterns, px a frame); a snapshot already in it is not
evaluated again. The figure puts each run's learned and unlearned remaining ratio against its
training frames, beside the training remaining ratio from progress.csv.
"""
import argparse
import csv
import glob
import json
import os
import subprocess
import sys
import tempfile

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402
from training_log import trailing_mean, training_rows  # noqa: E402

COLUMNS = ('snapshot', 'frames', 'learned_remaining_gt', 'unlearned_remaining_gt',
           'learned_hausdorff', 'episodes_per_pattern', 'learned_speed')


def snapshot_frames(path):
    ckpt = torch.load(path, map_location='cpu', weights_only=True)
    return int(ckpt['counters']['frames'])


def evaluate(path, episodes, seed):
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, '-m', 'rlp_policy_pkg.evaluate', '--policy', path, '--name', 'run',
               '--patterns', 'all', '--episodes', str(episodes), '--tau', '1', '--seed', str(seed),
               '--figure-episodes', '0', '--out', out, '--no-progress']
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(out, 'eval_summary.json')) as f:
            s = json.load(f)['run']['1.0']
    return s


def update_run(run, episodes, seed):
    table = os.path.join(run, 'heldout.csv')
    rows = []
    if os.path.exists(table):
        with open(table, newline='') as f:
            rows = list(csv.DictReader(f))
    done = {r['snapshot'] for r in rows}
    for path in sorted(glob.glob(os.path.join(run, 'snapshots', '*.pt'))):
        name = os.path.basename(path)
        if name in done:
            continue
        frames = snapshot_frames(path)
        s = evaluate(path, episodes, seed)
        rows.append({'snapshot': name, 'frames': frames,
                     'learned_remaining_gt': s['learned_mean_remaining_gt'],
                     'unlearned_remaining_gt': s['unlearned_mean_remaining_gt'],
                     'learned_hausdorff': s['learned_mean_hausdorff'],
                     'episodes_per_pattern': episodes,
                     'learned_speed': s.get('learned_mean_speed')})
        print(f'{run}: {name} at {frames} frames: learned {s["learned_mean_remaining_gt"]:.3f}, '
              f'unlearned {s["unlearned_mean_remaining_gt"]:.3f}, the dot '
              f'{s.get("learned_mean_speed") or float("nan"):.2f} px a frame', flush=True)
        rows.sort(key=lambda r: int(r['frames']))
        with open(table + '.tmp', 'w', newline='') as f:
            w = csv.DictWriter(f, COLUMNS)
            w.writeheader()
            w.writerows(rows)
        os.replace(table + '.tmp', table)
    return rows


def training_curve(run, window=10):
    """progress.csv's remaining ratio (training_log.training_rows), a mean over `window` iterations."""
    rows = training_rows(run)
    remaining = [float(r['remaining_gt']) for r in rows]
    return [int(r['frames']) for r in rows], trailing_mean(remaining, window)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('runs', nargs='+')
    p.add_argument('--episodes', type=int, default=3, help='episodes per pattern (default 3)')
    p.add_argument('--seed', type=int, default=900_000, help='base of the evaluation scene seeds')
    p.add_argument('--out', required=True, help='the figure (png)')
    p.add_argument('--plot-only', action='store_true', help='evaluate nothing new')
    p.add_argument('--ymax', type=float, default=1.02, help='top of the y axis (fine-tuning: ~0.2)')
    args = p.parse_args()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, run in enumerate(args.runs):
        label = os.path.basename(os.path.normpath(run))
        color = f'C{k}'
        frames, remaining = training_curve(run)
        ax.plot(frames, remaining, color=color, alpha=0.5, linewidth=1,
                label=f'{label}: training (its tau, mean of 10 iterations)')
        if args.plot_only:
            path = os.path.join(run, 'heldout.csv')
            with open(path, newline='') as f:
                rows = list(csv.DictReader(f)) if os.path.exists(path) else []
        else:
            rows = update_run(run, args.episodes, args.seed)
        if rows:
            x = [int(r['frames']) for r in rows]
            ax.plot(x, [float(r['learned_remaining_gt']) for r in rows], 'o-', color=color,
                    label=f'{label}: learned, tau = 1')
            ax.plot(x, [float(r['unlearned_remaining_gt']) for r in rows], 's--', color=color,
                    label=f'{label}: unlearned, tau = 1')
    if args.ymax > 0.128:
        ax.axhline(0.128, color='k', linestyle=':', linewidth=1, label="paper's SDC, learned, tau = 1")
    ax.set_xlabel('training frames')
    ax.set_ylabel('remaining ratio (ground truth)')
    ax.set_ylim(0, args.ymax)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f'wrote {args.out}')


if __name__ == '__main__':
    main()
