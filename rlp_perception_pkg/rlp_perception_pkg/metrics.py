"""Evaluation metrics: the remaining ratio (paper eq 25), the laser path and the
Hausdorff distance between a pattern and a path, all in pixel coordinates (x, y)."""
import math

import numpy as np
from scipy.spatial.distance import directed_hausdorff


def remaining_ratio(remaining, original):
    """lambda = sum(remaining pattern) / sum(original pattern) (eq 25).

    Each argument is a pixel count or a mask (nonzero = pattern). 0 for an empty
    original pattern: nothing was there to remain."""
    remaining = _count(remaining)
    original = _count(original)
    return remaining / original if original else 0.0


def mask_points(mask):
    """The (x, y) pixel coordinates of a mask's nonzero pixels, K x 2 float."""
    ys, xs = np.nonzero(np.asarray(mask))
    return np.stack([xs, ys], axis=1).astype(np.float64)


def hausdorff_distance(pattern_points, path_points):
    """Symmetric Hausdorff distance max(h(A, B), h(B, A)) between two point sets
    (K x 2 and M x 2; see mask_points), with SciPy's directed_hausdorff; inf if either
    is empty."""
    a = np.asarray(pattern_points, np.float64).reshape(-1, 2)
    b = np.asarray(path_points, np.float64).reshape(-1, 2)
    if len(a) == 0 or len(b) == 0:
        return math.inf
    return float(max(directed_hausdorff(a, b)[0], directed_hausdorff(b, a)[0]))


class LaserPath:
    """The laser centroids of one episode, in order; frames without a laser are skipped."""

    def __init__(self):
        self._points = []

    def reset(self):
        self._points.clear()

    def append(self, centroid):
        x, y = centroid
        if math.isfinite(x) and math.isfinite(y):
            self._points.append((float(x), float(y)))

    def __len__(self):
        return len(self._points)

    @property
    def points(self):
        """M x 2 float array of (x, y)."""
        return np.asarray(self._points, np.float64).reshape(-1, 2)


def _count(x):
    x = np.asarray(x)
    return int(np.count_nonzero(x)) if x.ndim else int(x)

