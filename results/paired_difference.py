"""The difference of two evaluations over the same episodes: mean ± its standard error.

    python results/paired_difference.py A/eval_episodes.csv B/eval_episodes.csv [--column remaining_gt]

Two runs of the evaluation CLI with the same --seed and --episodes draw the same scenes, so
each episode of A has its twin in B (same pattern, same scene seed). The mean of A − B over the
twins, learned and unlearned patterns apart, with the standard error of that mean, tells a real
difference from the scatter of the scenes far better than the two means alone: it is how
comparison/README.md's "paired" rows were made. Rows with no twin are left out and counted.
"""
import argparse
import csv
import math
import sys


def read_episodes(path, column):
    """{(pattern, seed, tau): (learned, value)} of an eval_episodes.csv."""
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    if rows and column not in rows[0]:
        raise SystemExit(f'paired_difference: {path} has no column {column!r}')
    return {(r['pattern'], r['seed'], r['tau']): (r['learned'] == 'True', float(r[column]))
            for r in rows}


def paired(a, b):
    """{'learned' | 'unlearned': (n, mean of a − b, its standard error)}, plus 'unpaired'."""
    out = {}
    for group, learned in (('learned', True), ('unlearned', False)):
        diffs = [a[k][1] - b[k][1] for k in a if k in b and a[k][0] == learned]
        n = len(diffs)
        if n == 0:
            continue
        mean = sum(diffs) / n
        se = math.sqrt(sum((d - mean) ** 2 for d in diffs) / (n - 1) / n) if n > 1 else math.nan
        out[group] = (n, mean, se)
    out['unpaired'] = len(a.keys() ^ b.keys())
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('a', help="eval_episodes.csv of the first run")
    p.add_argument('b', help="eval_episodes.csv of the run it is compared with")
    p.add_argument('--column', default='remaining_gt', help='the per-episode figure (default remaining_gt)')
    args = p.parse_args(argv)
    result = paired(read_episodes(args.a, args.column), read_episodes(args.b, args.column))
    for group in ('learned', 'unlearned'):
        if group in result:
            n, mean, se = result[group]
            print(f'{group}: A − B = {mean:+.4f} ± {se:.4f} over {n} paired episodes')
    if result['unpaired']:
        print(f"{result['unpaired']} episodes have no twin (other seeds, patterns or tau): left out")
    return 0


if __name__ == '__main__':
    sys.exit(main())
