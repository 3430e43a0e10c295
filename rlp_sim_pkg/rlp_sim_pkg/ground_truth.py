"""Ground truth for evaluation: which pattern texels the dot has covered (plane coordinates).

The board is gridded at 2 mm; a texel counts as covered once a frame's dot (radius 1.5 cm,
laser on, on the board) contains its centre. Only frame positions count, not the sweep in
between, because PRR reduces what the camera sees at frames.
"""
import numpy as np

from .patterns import BOARD_SIZE
from .scene import DOT_RADIUS

GRID_PX = 250                       # 2 mm texels over the 0.5 m board
_PX = GRID_PX / BOARD_SIZE          # texels per metre
_R = int(np.ceil(DOT_RADIUS * _PX)) + 1
_DY, _DX = np.mgrid[-_R:_R + 1, -_R:_R + 1]


class Coverage:
    """Pattern texels of one episode and those the dot has covered."""

    def __init__(self, pattern, scene):
        ink = pattern.ink(GRID_PX, BOARD_SIZE, scene.texture_offset, scene.texture_rotation)
        # padded by the dot's reach so a dot at the board's edge needs no clipping
        self.ink = np.pad(ink, _R + 1)
        self.covered = np.zeros_like(self.ink)
        self.total = int(ink.sum())
        self.left = self.total

    def cover(self, xy):
        """Mark the texels under a dot centred at plane point xy (m), on the board."""
        col = (xy[0] + BOARD_SIZE / 2) * _PX - 0.5 + _R + 1
        row = (BOARD_SIZE / 2 - xy[1]) * _PX - 0.5 + _R + 1
        c, r = int(round(col)), int(round(row))
        disc = (_DX + c - col) ** 2 + (_DY + r - row) ** 2 <= (DOT_RADIUS * _PX) ** 2
        win = (slice(r - _R, r + _R + 1), slice(c - _R, c + _R + 1))
        self.left -= int(np.count_nonzero(disc & self.ink[win] & ~self.covered[win]))
        self.covered[win] |= disc

    @property
    def remaining(self):
        """True remaining ratio: uncovered pattern texels / pattern texels."""
        return self.left / max(self.total, 1)
