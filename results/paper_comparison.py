"""A group of training runs evaluated side by side with the paper's numbers (issue 15).

    python results/paper_comparison.py --group curricula \
        --run eie=runs/cmp_eie --run ere=runs/cmp_ere --run lic=runs/cmp_lic --run sdc=runs/cmp_sdc \
        --out results/comparison/curricula

Each run's actor (RUN/policy.pt, else RUN/checkpoint.pt) is evaluated with the evaluation CLI at
tau = 1 (50 seeded episodes per pattern by default; mean actions), into OUT/eval/. OUT/comparison.md
then holds the paper's layout: Table 8 (remaining ratio, learned patterns) and Table 7
(Hausdorff, unlearned) with the paper's rows beside ours where the paper prints them, Tables 6
and 9 with ours only (our copy of the paper has no numbers for them), and OUT/curves.png the
training curves of the group (the analogues of Figs. 13, 15 and 16: reward per frame and
remaining ratio against frames).
"""
import argparse
import csv
import os
import subprocess
import sys

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# Table 8 of the paper: remaining ratio per learned pattern (a)-(o), then the average; tau = 1.
# 'baseline' is EIE evaluated in its own fixed scene (the paper's upper bound).
PAPER_TABLE8 = {
    'baseline': [0.0748, 0.1154, 0.0751, 0.0213, 0.0294, 0.0428, 0.0655, 0.0561,
                 0.0763, 0.1221, 0.0503, 0.1142, 0.1135, 0.0871, 0.1873, 0.082],
    'eie': [0.6313, 0.594, 0.7325, 1.0, 0.5728, 0.4202, 0.28, 0.6779,
            0.7844, 0.9082, 0.9145, 0.3113, 0.9399, 0.7869, 0.9137, 0.6978],
    'ere': [0.147, 0.2486, 0.1945, 0.2114, 0.1225, 0.1787, 0.3163, 0.2796,
            0.362, 0.2933, 0.2239, 0.2146, 0.103, 0.1723, 0.292, 0.2239],
    'lic': [0.1725, 0.125, 0.3829, 0.1778, 0.1456, 0.1449, 0.2363, 0.3333,
            0.6889, 0.339, 0.3846, 0.3089, 0.1802, 0.2455, 0.2168, 0.2721],
    'sdc': [0.1509, 0.1733, 0.0364, 0.1577, 0.1092, 0.0531, 0.1054, 0.0564,
            0.2551, 0.1504, 0.1162, 0.1108, 0.0772, 0.2048, 0.1648, 0.1281],
}
# Table 7: Hausdorff distance per unlearned pattern (a)-(e) (the paper's units; no average).
PAPER_TABLE7 = {
    'eie': [44.38, 37.64, 47.8, 35.44, 22.09],
    'ere': [68.0, float('inf'), 44.04, 35.84, 13.03],
    'lic': [62.96, 37.0, 47.8, 34.2, 11.4],
    'sdc': [64.77, 36.24, 48.16, 30.08, 11.4],
}
TABLES = (  # (our CSV stem, title, the paper's rows)
    ('remaining_gt_learned', 'Table 8: remaining ratio, learned patterns, tau = 1', PAPER_TABLE8),
    ('remaining_gt_unlearned', 'Table 9: remaining ratio, unlearned patterns, tau = 1', None),
    ('hausdorff_learned', 'Table 6: Hausdorff distance (px), learned patterns, tau = 1', None),
    ('hausdorff_unlearned', 'Table 7: Hausdorff distance, unlearned patterns, tau = 1 '
     "(the paper's in its own units, ours in px)", PAPER_TABLE7),
)


def actor_path(run):
    for name in ('policy.pt', 'checkpoint.pt'):
        path = os.path.join(run, name)
        if os.path.exists(path):
            return path
    raise SystemExit(f'paper_comparison: {run} has no policy.pt or checkpoint.pt')


def evaluate(runs, out, episodes, seed):
    cmd = [sys.executable, '-m', 'rlp_policy_pkg.evaluate',
           '--policy', *[actor_path(r) for r in runs.values()], '--name', *runs,
           '--patterns', 'all', '--episodes', str(episodes), '--tau', '1', '--seed', str(seed),
           '--out', out]
    subprocess.run(cmd, check=True)


def read_table(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def markdown_table(stem, title, paper, eval_dir):
    header, rows = read_table(os.path.join(eval_dir, f'{stem}_tau1.0.csv'))
    lines = [f'### {title}', '', '| ' + ' | '.join(header) + ' |',
             '| ' + ' | '.join(['---'] * len(header)) + ' |']
    for row in rows:
        cells = [row[0]] + [_cell(v, stem) for v in row[1:]]
        lines.append('| ' + ' | '.join(cells) + ' |')
    names = {r[0] for r in rows}
    for name, values in (paper or {}).items():
        if name in names or name == 'baseline':
            values = values + [float('nan')] * (len(header) - 1 - len(values))
            label = 'paper: EIE, its own fixed scene' if name == 'baseline' else f'paper: {name}'
            lines.append('| ' + ' | '.join([label] + [_cell(v, stem) for v in values]) + ' |')
    return lines + ['']


def _cell(v, stem):
    v = float(v)
    if np.isnan(v):
        return '—'
    if np.isinf(v):
        return 'inf'
    return f'{v:.2f}' if stem.startswith('hausdorff') else f'{v:.4f}'


def curves(runs, path):
    fig, (ax_r, ax_l) = plt.subplots(1, 2, figsize=(11, 4))
    for name, run in runs.items():
        with open(os.path.join(run, 'progress.csv'), newline='') as f:
            rows = list(csv.DictReader(f))
        frames = np.array([int(r['frames']) for r in rows])
        per_frame = np.array([float(r['episode_reward']) / max(float(r['episode_length']), 1)
                              for r in rows])
        remaining = np.array([float(r['remaining_gt']) for r in rows])
        ax_r.plot(frames, _smooth(per_frame), label=name)
        ax_l.plot(frames, _smooth(remaining), label=name)
    ax_r.set_ylabel('training reward per frame (smoothed)')
    ax_l.set_ylabel('training remaining ratio (smoothed)')
    for ax in (ax_r, ax_l):
        ax.set_xlabel('training frames')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _smooth(y, k=10):
    if len(y) < k:
        return y
    return np.convolve(y, np.ones(k) / k, mode='same')


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--group', required=True, help='a title: curricula, networks, rewards, ...')
    p.add_argument('--run', action='append', required=True, metavar='NAME=DIR')
    p.add_argument('--episodes', type=int, default=50, help='episodes per pattern (default 50)')
    p.add_argument('--seed', type=int, default=0, help='base of the evaluation scene seeds')
    p.add_argument('--out', required=True)
    p.add_argument('--skip-eval', action='store_true', help='reuse OUT/eval/')
    args = p.parse_args()
    runs = dict(r.split('=', 1) for r in args.run)
    eval_dir = os.path.join(args.out, 'eval')
    os.makedirs(eval_dir, exist_ok=True)
    if not args.skip_eval:
        evaluate(runs, eval_dir, args.episodes, args.seed)
    curves(runs, os.path.join(args.out, 'curves.png'))
    lines = [f'# The {args.group} comparison', '',
             'Runs: ' + ', '.join(f'{n} (`{d}`)' for n, d in runs.items()) + '.',
             f'Evaluation: {args.episodes} seeded episodes per pattern, tau = 1, mean actions '
             '(`eval/`). Training curves: `curves.png`.', '']
    for stem, title, paper in TABLES:
        lines += markdown_table(stem, title, paper, eval_dir)
    with open(os.path.join(args.out, 'comparison.md'), 'w') as f:
        f.write('\n'.join(lines))
    print(f"wrote {os.path.join(args.out, 'comparison.md')}")


if __name__ == '__main__':
    main()
