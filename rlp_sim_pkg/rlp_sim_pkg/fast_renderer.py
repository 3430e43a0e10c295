"""The fast renderer: the scene as homography warps, with the camera matrices of scene.py.

The board and the background are planes, so each is a cv2.warpPerspective of its texture.
Per episode the static picture is rendered once, 4x supersampled and area-averaged down
(the strokes are only ~2 px wide at 96 x 96); per frame only the dot is drawn: the 1.5 cm
disc's outline mapped through the board homography, and the pixels whose centres it holds
(no anti-aliasing), as pybullet's TinyRenderer fills its disc.
"""
import cv2
import numpy as np

from .patterns import BOARD_SIZE
from .scene import BACKGROUND_SIZE, DOT_RADIUS
from .textures import board_texture, scene_background, texture_to_plane

SUPERSAMPLE = 4
DOT_COLOUR = (255, 0, 0)
DOT_SIDES = 16
_CIRCLE = DOT_RADIUS * np.stack([np.cos(np.arange(DOT_SIDES) * 2 * np.pi / DOT_SIDES),
                                 np.sin(np.arange(DOT_SIDES) * 2 * np.pi / DOT_SIDES)], axis=1)


def _supersampled(h, k):
    """Homography to pixels of a k-times larger image (pixel centres at integers)."""
    t = np.array([[k, 0, (k - 1) / 2], [0, k, (k - 1) / 2], [0, 0, 1.0]])
    return t @ h


def static_image(scene, board_rgb, background_rgb, k=SUPERSAMPLE):
    """The scene without the dot, RGB uint8 (height, width, 3)."""
    w, h = scene.width * k, scene.height * k
    hb = _supersampled(scene.board_homography(), k)
    hg = _supersampled(scene.background_homography(), k)
    bg = cv2.warpPerspective(background_rgb, hg @ texture_to_plane(background_rgb.shape[0],
                                                                    BACKGROUND_SIZE),
                             (w, h), flags=cv2.INTER_LINEAR, borderValue=(255, 255, 255))
    m_board = hb @ texture_to_plane(board_rgb.shape[0], BOARD_SIZE)
    board = cv2.warpPerspective(board_rgb, m_board, (w, h), flags=cv2.INTER_LINEAR)
    ones = np.full(board_rgb.shape[:2], 255, np.uint8)
    mask = cv2.warpPerspective(ones, m_board, (w, h), flags=cv2.INTER_LINEAR) >= 128
    big = np.where(mask[..., None], board, bg)
    return cv2.resize(big, (scene.width, scene.height), interpolation=cv2.INTER_AREA)


def dot_outlines(homographies, hits):
    """Pixel outlines (n, DOT_SIDES, 2) of dots at plane points hits (n, 2)."""
    pts = hits[:, None, :] + _CIRCLE                              # (n, S, 2)
    hom = np.concatenate([pts, np.ones(pts.shape[:2] + (1,))], axis=2)
    img = np.einsum('nij,nsj->nsi', homographies, hom)
    return img[..., :2] / img[..., 2:]


def draw_dots(images, outlines, indices=None):
    """Paint dots into images (N, H, W, 3) in place: outline k (n, S, 2) into image indices[k].

    A pixel is painted when its centre lies inside the convex outline: TinyRenderer's rule
    (one sample per pixel). cv2.fillPoly also paints every pixel an edge passes through,
    which drew the dot at about 1.9 times its area. One numpy pass for all n dots: this is
    on BatchedWorld's step.
    """
    if len(outlines) == 0:
        return
    idx = np.arange(len(outlines)) if indices is None else np.asarray(indices)
    h, w = images.shape[1:3]
    lo = np.floor(outlines.min(axis=1)).astype(int)                       # (n, 2)
    span = np.arange(int((np.ceil(outlines.max(axis=1)) - lo).max()) + 1)
    xs = (lo[:, 0, None] + span)[:, None, None, :]                         # (n, 1, 1, m)
    ys = (lo[:, 1, None] + span)[:, None, :, None]                         # (n, 1, m, 1)
    a = outlines[:, :, None, None, :]                                      # (n, S, 1, 1, 2)
    e = (np.roll(outlines, -1, axis=1) - outlines)[:, :, None, None, :]
    cross = e[..., 0] * (ys - a[..., 1]) - e[..., 1] * (xs - a[..., 0])   # (n, S, m, m)
    inside = np.all(cross >= 0, axis=1) | np.all(cross <= 0, axis=1)      # (n, m, m)
    inside &= (xs[:, 0] >= 0) & (xs[:, 0] < w) & (ys[:, 0] >= 0) & (ys[:, 0] < h)
    k, r, c = np.nonzero(inside)
    images[idx[k], ys[k, 0, r, 0], xs[k, 0, 0, c]] = DOT_COLOUR


class FastRenderer:
    """Renders one scene: call `render(hit)` each frame (hit: plane point or None)."""

    def __init__(self, scene, pattern=None):
        self.scene = scene
        self.board_rgb = board_texture(scene, pattern)
        self.background_rgb = scene_background(scene)
        self.base = static_image(scene, self.board_rgb, self.background_rgb)
        self.homography = scene.board_homography()

    def render(self, hit=None):
        img = self.base.copy()
        if hit is not None and np.all(np.isfinite(hit)):
            draw_dots(img[None], dot_outlines(self.homography[None], np.asarray(hit, float)[None]))
        return img
