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
    """The mean of each point and the k - 1 before it (no padding at the ends), over the finite
    ones: an iteration in which no episode ended logs NaN, which must not blank the rest of
    the curve. NaN where a window holds no finite point."""
    y = np.asarray(y, float)
    finite = np.isfinite(y)
    c = np.cumsum(np.insert(np.where(finite, y, 0.0), 0, 0.0))
    m = np.cumsum(np.insert(finite.astype(float), 0, 0.0))
    start = np.arange(len(y)) + 1 - np.minimum(np.arange(1, len(y) + 1), k)
    counts = m[1:] - m[start]
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.where(counts > 0, (c[1:] - c[start]) / counts, np.nan)
