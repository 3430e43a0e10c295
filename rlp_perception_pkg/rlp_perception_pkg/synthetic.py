"""Synthetic camera frames for PRR tests and benchmarks, without the simulator.

A scene is the docs/design.md picture in miniature: a white 0.5 m board seen under a
homography, black strokes 2 cm wide on it, a saturated red disc of radius 1.5 cm where
the beam hits it, and a Perlin-like colourful background. Frames are drawn 4x larger
and area-averaged down, so edges are anti-aliased the way a renderer's are.

Board coordinates (u, v) are metres from the board centre, u to the right and v up, as
seen by the camera.
"""
from dataclasses import dataclass, field

import cv2
import numpy as np

BOARD_SIDE = 0.5            # m
STROKE_WIDTH = 0.02         # m
DOT_RADIUS = 0.015          # m
SUPERSAMPLE = 4


@dataclass
class Scene:
    """Everything needed to draw frames of one episode; see random_scene()."""

    size: tuple = (96, 96)                       # (height, width) in pixels
    homography: np.ndarray = None                # board (u, v) in m -> pixel (x, y)
    background: np.ndarray = None                # (H, W, 3) uint8 RGB
    board_rgb: tuple = (255, 255, 255)
    dot_rgb: tuple = (235, 20, 20)
    strokes: list = field(default_factory=list)  # polylines in board coordinates, (K, 2)

    def board_mask(self, min_coverage=0.5):
        """Ground truth: pixels at least min_coverage (0..1) of which lie on the board;
        min_coverage=0 gives every pixel that touches it."""
        corners = _project(_supersampled(self.homography), _board_corners())
        return self._coverage(corners, min_coverage)

    def dot_mask(self, dot_uv, min_coverage=0.5):
        """Ground truth: the pixels of a dot at board point dot_uv, as board_mask()."""
        circle = np.asarray(dot_uv, float) + DOT_RADIUS * _unit_circle()
        return self._coverage(_project(_supersampled(self.homography), circle), min_coverage)

    def _coverage(self, polygon, min_coverage):
        h, w = self.size
        big = np.zeros((h * SUPERSAMPLE, w * SUPERSAMPLE), np.uint8)
        cv2.fillPoly(big, [_fixed(polygon)], 255, cv2.LINE_8, 4)
        small = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA)
        return small > 255 * min_coverage

    def dot_pixel(self, uv):
        """Where the centre of a dot at board point uv appears, in pixels (x, y)."""
        return _project(self.homography, np.asarray([uv], float))[0]

    def render(self, dot_uv=None, dot_xy=None, red_patch=None):
        """One RGB frame. dot_uv puts the laser on the board; dot_xy puts it at an image
        point (x, y) regardless of the board, e.g. on the background; red_patch is an
        (x0, y0, x1, y1) pixel rectangle painted red on the background."""
        h, w = self.size
        s = SUPERSAMPLE
        big = cv2.resize(self.background, (w * s, h * s), interpolation=cv2.INTER_NEAREST)
        if red_patch is not None:
            x0, y0, x1, y1 = (int(round(c * s)) for c in red_patch)  # pixel edges
            big[y0:y1, x0:x1] = self.dot_rgb
        hs = _supersampled(self.homography)
        cv2.fillConvexPoly(big, _fixed(_project(hs, _board_corners())), self.board_rgb,
                           cv2.LINE_AA, 4)
        # Pixels per metre at the board centre, for stroke widths and off-board dots.
        c, du, dv = _project(hs, np.array([[0, 0], [0.01, 0], [0, 0.01]]))
        px_per_m = (np.hypot(*(du - c)) + np.hypot(*(dv - c))) / 0.02
        width = max(1, int(round(STROKE_WIDTH * px_per_m)))
        for line in self.strokes:  # foreshortening of the width is ignored
            cv2.polylines(big, [_fixed(_project(hs, line))], False, (0, 0, 0), width,
                          cv2.LINE_AA, 4)
        if dot_uv is not None:
            circle = np.asarray(dot_uv, float) + DOT_RADIUS * _unit_circle()
            cv2.fillPoly(big, [_fixed(_project(hs, circle))], self.dot_rgb, cv2.LINE_AA, 4)
        if dot_xy is not None:
            radius = DOT_RADIUS * px_per_m
            circle = _project(_supersampled(np.eye(3)), np.asarray([dot_xy], float))
            circle = circle + radius * _unit_circle()
            cv2.fillPoly(big, [_fixed(circle)], self.dot_rgb, cv2.LINE_AA, 4)
        return cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA)


def random_scene(seed, tau=1.0, size=(96, 96), pattern='circle'):
    """A scene with the board near the image centre. At tau = 0 pose and background are
    fixed; at tau > 0 they are jittered, the background gets random colours and the
    board's brightness varies (lighting)."""
    rng = np.random.default_rng(seed)
    h, w = size
    side_px = 55.0 * min(h, w) / 96.0
    jitter = tau * rng.uniform(-1, 1, 8)
    centre = np.array([w / 2, h / 2]) + 4.0 * jitter[:2]
    angle = np.deg2rad(15.0) * jitter[2]
    scale = side_px / BOARD_SIDE * (1 + 0.08 * jitter[3])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    # Image y runs down while board v runs up.
    corners_img = [centre + scale * rot @ np.array([u, -v]) for u, v in _board_corners()]
    corners_img = np.asarray(corners_img) + 3.0 * tau * rng.uniform(-1, 1, (4, 2))
    homography = cv2.getPerspectiveTransform(_board_corners().astype(np.float32),
                                             corners_img.astype(np.float32))
    background = perlin_background(rng if tau > 0 else np.random.default_rng(0), size)
    gain = 1.0 - 0.2 * tau * rng.random()
    board_rgb = tuple(int(255 * gain) for _ in range(3))
    dot_rgb = tuple(int(c * (1.0 - 0.2 * tau * rng.random())) for c in (235, 20, 20))
    return Scene(size, homography, background, board_rgb, dot_rgb, pattern_strokes(pattern))


def perlin_background(rng, size):
    """Smooth multi-octave value noise mapped through a ramp of three random colours.

    The ramp runs in HSV (hue along the shorter arc), so it stays colourful: a blend of
    complementary colours in RGB would pass through gray, i.e. through the board's
    colour, which no colour threshold could tell from the board.
    """
    h, w = size
    noise = np.zeros((h, w), np.float32)
    for cells, amplitude in ((3, 1.0), (6, 0.5), (12, 0.25), (24, 0.125)):
        grid = rng.random((cells + 1, cells + 1)).astype(np.float32)
        noise += amplitude * cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)
    noise = (noise - noise.min()) / max(float(np.ptp(noise)), 1e-6)
    hue = rng.uniform(0, 360, 3)
    sat = rng.uniform(0.45, 1.0, 3)
    val = rng.uniform(0.25, 1.0, 3)
    t = noise * 2.0
    k = np.minimum(t.astype(int), 1)               # which segment of the ramp
    f = t - k
    dh = (hue[k + 1] - hue[k] + 180) % 360 - 180
    hsv = np.stack([(hue[k] + f * dh) % 360,
                    sat[k] + f * (sat[k + 1] - sat[k]),
                    val[k] + f * (val[k + 1] - val[k])], -1).astype(np.float32)
    rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)     # float HSV: H in degrees, S, V in 0..1
    return np.clip(rgb * 255 + 0.5, 0, 255).astype(np.uint8)


def pattern_strokes(name):
    """Polylines (board coordinates, m) of a few test patterns within 0.36 m."""
    phi = np.linspace(0, 2 * np.pi, 181)
    if name == 'circle':
        return [0.12 * np.stack([np.cos(phi), np.sin(phi)], 1)]
    if name == 'lemniscate':
        d = 1 + np.sin(phi) ** 2
        return [0.17 * np.stack([np.cos(phi) / d, np.sin(phi) * np.cos(phi) / d], 1)]
    if name == 'line':
        return [np.array([[-0.15, 0.0], [0.15, 0.0]])]
    if name == 'none':
        return []
    raise ValueError(f'unknown pattern {name!r}')


def _board_corners():
    half = BOARD_SIDE / 2
    return np.array([[-half, half], [half, half], [half, -half], [-half, -half]])


def _unit_circle(n=32):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([np.cos(a), np.sin(a)], 1)


def _project(homography, points):
    p = np.c_[points, np.ones(len(points))] @ homography.T
    return p[:, :2] / p[:, 2:]


def _supersampled(homography):
    """The homography into the 4x canvas. Pixel centres are at integer coordinates (the
    OpenCV convention), so small pixel x covers big pixels 4x..4x+3, centred at 4x+1.5."""
    offset = (SUPERSAMPLE - 1) / 2
    return np.array([[SUPERSAMPLE, 0, offset], [0, SUPERSAMPLE, offset], [0, 0, 1]]) @ homography


def _fixed(points, shift=4):
    """Points as the int32 fixed-point (shift bits) array cv2's drawing calls take."""
    return np.round(np.asarray(points) * (1 << shift)).astype(np.int32)
