"""A training run's progress.csv as the results scripts plot it (heldout_curve, paper_comparison)."""
import csv
import math
import os

import numpy as np


def training_rows(run):
    """RUN/progress.csv's rows without the iterations right after a restart (column restarted:
    they hold only the episodes a checkpoint cut short, ended early) and those in which no
    episode ended."""
    with open(os.path.join(run, 'progress.csv'), newline='') as f:
        return [r for r in csv.DictReader(f) if float(r.get('restarted') or 0) == 0
                and not math.isnan(float(r['remaining_gt']))]


def trailing_mean(y, k=10):
    """The mean of each point and the k - 1 before it (no padding at the ends)."""
    c = np.cumsum(np.insert(np.asarray(y, float), 0, 0.0))
    n = np.minimum(np.arange(1, len(y) + 1), k)
    return (c[1:] - c[np.arange(1, len(y) + 1) - n]) / n
