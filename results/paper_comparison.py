"""A group of training runs evaluated side by side with the paper's numbers (issue 15).

    python results/paper_comparison.py --group curricula \
        --run eie=runs/cmp_eie --run ere=runs/cmp_ere --run lic=runs/cmp_lic --run sdc=runs/cmp_sdc \
        --out results/comparison/curricula

Each run's actor (RUN/policy.pt, else RUN/checkpoint.pt) is evaluated with the evaluation CLI at
tau = 1 (50 seeded episodes per pattern by default; mean actions), into OUT/eval_runs/NAME/, once:
a run is evaluated again only when its actor file's contents change (a finished run's policy.pt
after an unfinished run's checkpoint), so runs can be added as they finish. OUT/eval/ holds
their merged tables (the evaluation CLI's layout). OUT/comparison.md then holds the paper's
layout: Table 8 (remaining ratio, learned patterns) and Table 7
(Hausdorff, unlearned) with the paper's rows beside ours where the paper prints them, Tables 6
and 9 with ours only (our copy of the paper has no numbers for them), and OUT/curves.png the
training curves of the group (the analogues of Figs. 13, 15 and 16: reward per frame and
remaining ratio against frames).
"""
import argparse
import csv
import hashlib
import json
import os
import subprocess
import sys

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rlp_policy_pkg.evaluation_stats import merge_summary, stats_from_summary  # noqa: E402
from rlp_policy_pkg.evaluation_tables import write_tables  # noqa: E402
from training_log import trailing_mean, training_rows  # noqa: E402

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


def evaluate(name, run, out, args):
    """RUN's actor at tau = 1 into OUT/eval_runs/NAME/ unless that holds this actor's evaluation
    with these settings (the evaluation CLI's eval_sources.json names the actor's path and
    SHA-256, the seed, episodes, patterns and tau)."""
    actor = actor_path(run)
    with open(actor, 'rb') as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    wanted = {'policy': actor, 'sha256': digest, 'episodes': args.episodes, 'seed': args.seed,
              'patterns': args.patterns, 'tau': [1.0], 'stochastic': False}
    where = os.path.join(out, 'eval_runs', name)
    sources = os.path.join(where, 'eval_sources.json')
    if os.path.isfile(sources):
        with open(sources) as f:
            if json.load(f).get(name) == wanted:
                print(f'{name}: evaluated before ({actor})')
                return where
    if args.skip_eval:
        raise SystemExit(f'paper_comparison: {name} has no evaluation of {actor} (drop --skip-eval)')
    os.makedirs(where, exist_ok=True)
    cmd = [sys.executable, '-m', 'rlp_policy_pkg.evaluate', '--policy', actor, '--name', name,
           '--patterns', args.patterns, '--episodes', str(args.episodes), '--tau', '1',
           '--seed', str(args.seed), '--num-envs', str(args.num_envs), '--out', where]
    subprocess.run(cmd, check=True)
    return where


def merged_tables(names_dirs, eval_dir):
    """The runs' eval_summary.json merged into eval_dir/ and its tables written there."""
    os.makedirs(eval_dir, exist_ok=True)
    summary = os.path.join(eval_dir, 'eval_summary.json')
    if os.path.exists(summary):
        os.remove(summary)                # only the runs of this group, as evaluated now
    merged = {}
    for name, where in names_dirs.items():
        with open(os.path.join(where, 'eval_summary.json')) as f:
            merged = merge_summary(summary, {name: json.load(f)[name]})
    write_tables(stats_from_summary(merged), eval_dir)


def read_table(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def markdown_table(stem, title, paper, eval_dir, baseline=False):
    """Our table `stem` with the paper's rows of the same names under it; with `baseline`
    also the paper's EIE in its own fixed scene (a row of its curricula table, Table 8)."""
    path = os.path.join(eval_dir, f'{stem}_tau1.0.csv')
    if not os.path.exists(path):          # e.g. --patterns without an unlearned one
        return []
    header, rows = read_table(path)
    lines = [f'### {title}', '', '| ' + ' | '.join(header) + ' |',
             '| ' + ' | '.join(['---'] * len(header)) + ' |']
    for row in rows:
        cells = [row[0]] + [_cell(v, stem) for v in row[1:]]
        lines.append('| ' + ' | '.join(cells) + ' |')
    names = {r[0] for r in rows}
    for name, values in (paper or {}).items():
        if name in names or (baseline and name == 'baseline'):
            label = 'paper: EIE, its own fixed scene' if name == 'baseline' else f'paper: {name}'
            cells = [_cell(v, stem) for v in paper_row(values, header[1:])]
            lines.append('| ' + ' | '.join([label] + cells) + ' |')
    return lines + ['']


def paper_row(values, columns):
    """The paper's numbers under our columns: '(c) ...' takes the paper's (c), 'mean' its
    average where it prints one (a 16th number) and our columns are all 15 of its patterns;
    anything else is nan."""
    letters = [c[1] if c.startswith('(') and c[2:3] == ')' else None for c in columns]
    patterns = [x for x in letters if x is not None]
    whole = len(values) == 16 and sorted(patterns) == list('abcdefghijklmno')
    row = []
    for column, letter in zip(columns, letters):
        k = ord(letter) - ord('a') if letter else -1
        if 0 <= k < min(len(values), 15):
            row.append(values[k])
        elif column == 'mean' and whole:
            row.append(values[15])
        else:
            row.append(float('nan'))
    return row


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
        rows = training_rows(run)
        frames = np.array([int(r['frames']) for r in rows])
        per_frame = np.array([float(r['episode_reward']) / max(float(r['episode_length']), 1)
                              for r in rows])
        remaining = np.array([float(r['remaining_gt']) for r in rows])
        ax_r.plot(frames, trailing_mean(per_frame), label=name)
        ax_l.plot(frames, trailing_mean(remaining), label=name)
    ax_r.set_ylabel('training reward per frame (smoothed)')
    ax_l.set_ylabel('training remaining ratio (smoothed)')
    for ax in (ax_r, ax_l):
        ax.set_xlabel('training frames')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--group', required=True, help='a title: curricula, networks, rewards, ...')
    p.add_argument('--run', action='append', required=True, metavar='NAME=DIR')
    p.add_argument('--episodes', type=int, default=50, help='episodes per pattern (default 50)')
    p.add_argument('--seed', type=int, default=0, help='base of the evaluation scene seeds')
    p.add_argument('--patterns', default='all', help="the evaluation CLI's --patterns (default all)")
    p.add_argument('--num-envs', type=int, default=50, help='episodes run in parallel (default 50)')
    p.add_argument('--out', required=True)
    p.add_argument('--skip-eval', action='store_true',
                   help='evaluate nothing: every run must have its evaluation in OUT/eval_runs/')
    args = p.parse_args()
    runs = dict(r.split('=', 1) for r in args.run)
    eval_dir = os.path.join(args.out, 'eval')
    merged_tables({name: evaluate(name, run, args.out, args) for name, run in runs.items()}, eval_dir)
    curves(runs, os.path.join(args.out, 'curves.png'))
    lines = [f'# The {args.group} comparison', '',
             'Runs: ' + ', '.join(f'{n} (`{d}`)' for n, d in runs.items()) + '.',
             f'Evaluation: {args.episodes} seeded episodes per pattern, tau = 1, mean actions '
             '(`eval/`). Training curves: `curves.png`.', '']
    for stem, title, paper in TABLES:
        lines += markdown_table(stem, title, paper, eval_dir, baseline=args.group == 'curricula')
    with open(os.path.join(args.out, 'comparison.md'), 'w') as f:
        f.write('\n'.join(lines))
    print(f"wrote {os.path.join(args.out, 'comparison.md')}")


if __name__ == '__main__':
    main()
