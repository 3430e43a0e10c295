"""Frames and wall time a training run took to reach given remaining ratios (issue 14).

    python results/frames_to_reach.py results/training/ppo_sdc_*/progress.csv \
        [--levels 0.92 0.9 0.5 0.25 0.128] [--window 10] [--at 81920 204800 409600] [--skip-restarts]

A level counts as reached at the first iteration where the mean training remaining ratio
(ground truth, at the tau the run played) of the last `--window` iterations is at or below it;
a single iteration's figure is too noisy to count. `--at` also prints that mean at the first
iteration at or past each frame count. Prints a Markdown table, one row a run.

`--skip-restarts` leaves out the iterations that began with an episode restart (every
`ckpt_every`-th, and at a resume): they log only the episodes that ended within their frames
per env, the early failures, which biases the mean once episodes outlast an iteration. The
log's `restarted` column says which; logs from before it existed are read by the run's
`ckpt_every` (config.json beside the log): iteration numbers k * ckpt_every + 1.
"""
import argparse
import csv
import json
import os


def without_restarts(path, rows):
    """The rows of iterations that did not begin with an episode restart."""
    if rows and rows[0].get('restarted', '') != '':
        return [r for r in rows if r['restarted'] in ('', '0')]
    with open(os.path.join(os.path.dirname(os.path.abspath(path)), 'config.json')) as f:
        every = json.load(f)['config']['ckpt_every']
    return [r for r in rows if int(r['iteration']) % every != 1 % every]


def window_means(rows, key, window):
    """The mean of `key` over each iteration's last `window` iterations (fewer at the start)."""
    values = [float(r[key]) for r in rows]
    return [sum(values[max(0, i + 1 - window):i + 1]) / (i + 1 - max(0, i + 1 - window))
            for i in range(len(values))]


def first_reached(rows, means, level):
    """(frames, wall seconds) of the first iteration whose mean is <= level, or None."""
    for row, mean in zip(rows, means):
        if mean <= level:
            return int(row['frames']), float(row['wall_time'])
    return None


def mean_at(rows, means, frames):
    for row, mean in zip(rows, means):
        if int(row['frames']) >= frames:
            return mean
    return None


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('logs', nargs='+', help="runs' progress.csv files")
    p.add_argument('--levels', type=float, nargs='+', default=[0.92, 0.9, 0.5, 0.25, 0.128])
    p.add_argument('--window', type=int, default=10, help='iterations averaged (default 10)')
    p.add_argument('--at', type=int, nargs='*', default=[], metavar='FRAMES')
    p.add_argument('--skip-restarts', action='store_true',
                   help='leave out the iterations that began with an episode restart')
    args = p.parse_args()
    head = ['run', 'frames'] + [f'λ at {f // 1000}k' for f in args.at] + [f'to ≤ {v}' for v in args.levels]
    print('| ' + ' | '.join(head) + ' |')
    print('|' + ' --- |' * len(head))
    for path in args.logs:
        with open(path, newline='') as f:
            rows = list(csv.DictReader(f))
        if args.skip_restarts:
            rows = without_restarts(path, rows)
        if not rows:
            continue
        means = window_means(rows, 'remaining_gt', args.window)
        cells = [os.path.basename(os.path.dirname(os.path.abspath(path))), f"{int(rows[-1]['frames']) // 1000}k"]
        for frames in args.at:
            m = mean_at(rows, means, frames)
            cells.append('—' if m is None else f'{m:.3f}')
        for level in args.levels:
            hit = first_reached(rows, means, level)
            cells.append('not reached' if hit is None else f'{hit[0] // 1000}k ({hit[1] / 60:.0f} min)')
        print('| ' + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
