"""The evaluation's PNG figures (matplotlib, Agg backend: no display needed).

  path_figure        like the paper's Figs. 9-11: per pattern, the laser path over the initial
                     pattern (left) and the pattern reduced at the end (right)
  training_figures   like Figs. 13-14: episode reward and remaining ratio over training
                     frames, and the curriculum's tau, from training CSV logs
"""
import csv
import os

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rlp_sim_pkg.patterns import LEARNED, UNLEARNED  # noqa: E402

PAIRS_PER_ROW = 5
TRAINING_COLUMNS = ('frames', 'episode_reward', 'remaining', 'tau')
# held-out ground-truth remaining ratio per tau (imitation.py logs them every round)
HELDOUT_COLUMNS = ('remaining_gt_tau0', 'remaining_gt_tau1')


def path_figure(episodes, path, title='', remaining_label='λ GT', remaining='remaining_gt'):
    """One PNG: an image pair per episode (episodes.Episode with path and images); the
    right image is titled with `remaining_label` and the episode's field `remaining`."""
    rows = (len(episodes) + PAIRS_PER_ROW - 1) // PAIRS_PER_ROW
    cols = min(len(episodes), PAIRS_PER_ROW)
    fig, axes = plt.subplots(rows, 2 * cols, figsize=(2.4 * cols * 1.0, 1.35 * rows + 0.4),
                             squeeze=False)
    for ax in axes.ravel():
        ax.axis('off')
    for k, e in enumerate(episodes):
        left, right = axes[k // PAIRS_PER_ROW, 2 * (k % PAIRS_PER_ROW):][:2]
        left.imshow(e.first_image, interpolation='nearest')
        if len(e.path):
            left.plot(e.path[:, 0], e.path[:, 1], '-', color='red', lw=0.8)
            left.plot(e.path[:, 0], e.path[:, 1], '.', color='red', ms=1.5)
        right.imshow(e.last_image, interpolation='nearest')
        left.set_title(paper_label(e.pattern), fontsize=6, loc='left')
        right.set_title(f'{remaining_label} {getattr(e, remaining):.3f}', fontsize=6, loc='right')
    if title:
        fig.suptitle(title, fontsize=7)
    fig.tight_layout(pad=0.3)
    _save(fig, path)
    return path


def paper_label(pattern):
    """'(c) lemniscate': the letter of the paper's Fig. 3 (learned) or Fig. 11 (unlearned)."""
    for names in (LEARNED, UNLEARNED):
        if pattern in names:
            return f'({chr(97 + names.index(pattern))}) {pattern}'
    return pattern


def read_training_log(path):
    """A training CSV as {column: float array}; rows without 'frames' are skipped."""
    with open(path, newline='') as f:
        rows = [r for r in csv.DictReader(f) if r.get('frames') not in (None, '')]
    columns = {}
    names = TRAINING_COLUMNS + tuple(c for c in HELDOUT_COLUMNS if rows and c in rows[0])
    for name in names:
        values = []
        for r in rows:
            try:
                values.append(float(r.get(name, '') or 'nan'))
            except ValueError:
                values.append(float('nan'))
        columns[name] = np.asarray(values)
    return columns


def training_figures(paths, out_dir):
    """learning_curve.png (reward and remaining vs frames) and tau.png; returns their paths."""
    logs = [(_label(p, paths), read_training_log(p)) for p in paths]
    curve = os.path.join(out_dir, 'learning_curve.png')
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    for label, log in logs:
        _plot(top, log['frames'], log['episode_reward'], label)
        _plot(bottom, log['frames'], log['remaining'], label)
    top.set_ylabel('episode reward')
    bottom.set_ylabel('remaining ratio')
    bottom.set_xlabel('training frames')
    top.legend(fontsize=7)
    top.set_title('Learning curves (cf. paper Fig. 13)', fontsize=9)
    fig.tight_layout()
    _save(fig, curve)

    tau = os.path.join(out_dir, 'tau.png')
    fig, ax = plt.subplots(figsize=(6, 2.8))
    for label, log in logs:
        _plot(ax, log['frames'], log['tau'], label, smooth=False)
    ax.set_ylim(-0.05, 1.05)
    _finish(fig, ax, tau, 'training frames', 'tau (randomization level)',
            'Curriculum tau (cf. paper Fig. 14)')
    written = [curve, tau]

    heldout = [(label, log) for label, log in logs if all(c in log for c in HELDOUT_COLUMNS)]
    if heldout:
        path = os.path.join(out_dir, 'heldout_remaining.png')
        fig, ax = plt.subplots(figsize=(6, 3.2))
        for label, log in heldout:
            for column, style in zip(HELDOUT_COLUMNS, ('-o', '--s')):
                ok = np.isfinite(log[column])
                ax.plot(log['frames'][ok], log[column][ok], style, ms=3, lw=1,
                        label=f"{label} tau {column[-1]}")
        ax.set_ylim(0, 1.02)
        _finish(fig, ax, path, 'training frames (collected)', 'held-out remaining ratio (GT)',
                'Held-out episodes after each round, learned patterns')
        written.append(path)
    return written


def _plot(ax, x, y, label, smooth=True):
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) == 0:
        return
    line, = ax.plot(x, y, lw=0.6, alpha=0.35 if smooth and len(y) > 10 else 1.0, label=label)
    if smooth and len(y) > 10:
        k = max(2, len(y) // 20)           # moving average over ~5 % of the run
        ys = np.convolve(y, np.ones(k) / k, mode='valid')
        ax.plot(x[k - 1:], ys, lw=1.4, color=line.get_color())


def _label(path, paths):
    """A log's legend entry: its directory name (runs/sdc/train.csv -> sdc), else its stem."""
    parent = os.path.basename(os.path.dirname(os.path.abspath(path)))
    stems = [os.path.basename(os.path.dirname(os.path.abspath(p))) for p in paths]
    if parent and stems.count(parent) == 1:
        return parent
    return os.path.splitext(os.path.basename(path))[0]


def _finish(fig, ax, path, xlabel, ylabel, title):
    """Labels, title and legend of a one-axes figure, then save it."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)


def _save(fig, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
