"""Ground truth for evaluation: which pattern texels the dot has covered (plane coordinates).

The board is gridded at 2 mm; a texel counts as covered once a frame's dot (radius 1.5 cm,
laser on, on the board) contains its centre. Only frame positions count, not the sweep in
between, because PRR reduces what the camera sees at frames.
"""
import numpy as np

from .patterns import BOARD_SIZE
from .scene import DOT_RADIUS

GRID_PX = 250                       # 2 mm texels over the 0.5 m board
_PX = GRID_PX / BOARD_SIZE
_R = int(np.ceil(DOT_RADIUS * _PX)) + 1
_DY, _DX = np.mgrid[-_R:_R + 1, -_R:_R + 1]


class Coverage:
    """Pattern texels of one episode and those the dot has covered."""

    def __init__(self, pattern, scene):
        self.ink = pattern.ink(GRID_PX, BOARD_SIZE, scene.texture_offset, scene.texture_rotation)
        self.total = int(self.ink.sum())
        self.covered = np.zeros_like(self.ink)
        self.left = self.total

    def cover(self, xy):
        """Mark the texels under a dot centred at plane point xy (m)."""
        col = (xy[0] + BOARD_SIZE / 2) * _PX - 0.5
        row = (BOARD_SIZE / 2 - xy[1]) * _PX - 0.5
        c0, r0 = int(round(col)), int(round(row))
        disc = (((_DX + c0 - col) ** 2 + (_DY + r0 - row) ** 2) <= (DOT_RADIUS * _PX) ** 2)
        rs = slice(max(r0 - _R, 0), min(r0 + _R + 1, GRID_PX))
        cs = slice(max(c0 - _R, 0), min(c0 + _R + 1, GRID_PX))
        if rs.start >= rs.stop or cs.start >= cs.stop:
            return
        disc = disc[rs.start - (r0 - _R):rs.stop - (r0 - _R), cs.start - (c0 - _R):cs.stop - (c0 - _R)]
        new = disc & self.ink[rs, cs] & ~self.covered[rs, cs]
        self.left -= int(new.sum())
        self.covered[rs, cs] |= disc

    @property
    def remaining(self):
        """True remaining ratio: uncovered pattern texels / pattern texels."""
        return self.left / max(self.total, 1)
