"""Any drawing a user hands in is traced: a PNG's strokes are redrawn at the built-in
patterns' width, so a 1 px pen drawing and a marker drawing of one shape give one pattern,
which the servo baseline traces in closed loop.
"""
import pathlib
import sys

import cv2
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('rlp_sim_pkg', 'rlp_perception_pkg', 'rlp_policy_pkg'):
    sys.path.insert(0, str(ROOT / pkg))

from rlp_sim_pkg import patterns as P  # noqa: E402


def star(width, size=512):
    """A five-pointed star outline drawn with a `width` px anti-aliased pen."""
    img = np.full((size, size), 255, np.uint8)
    t = np.linspace(0, 2 * np.pi, 11)[:-1] + np.pi / 2
    r = np.where(np.arange(10) % 2 == 0, 0.42, 0.2) * size
    pts = np.stack([size / 2 + r * np.cos(t), size / 2 - r * np.sin(t)], axis=1)
    cv2.polylines(img, [np.round(pts * 16).astype(np.int32)], True, 0, width, cv2.LINE_AA,
                  shift=4)
    return img


def circle(width, size=512):
    img = np.full((size, size), 255, np.uint8)
    cv2.circle(img, (size // 2, size // 2), int(0.4 * size), 0, width, cv2.LINE_AA)
    return img


def hline(width, size=512):
    img = np.full((size, size // 2), 255, np.uint8)
    cv2.line(img, (size // 8, size // 4), (size - size // 8, size // 4), 0, width, cv2.LINE_AA)
    return img


def save(tmp_path, name, img):
    path = tmp_path / f'{name}.png'
    cv2.imwrite(str(path), img)
    return str(path)


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


@pytest.mark.parametrize('size', [96, 256])
def test_thin_and_marker_drawings_of_one_shape_give_one_pattern(tmp_path, size):
    masks = {w: P.resolve(save(tmp_path, f'star{w}', star(w))).ink(size) for w in (1, 2, 3, 20)}
    for w in (2, 3, 20):
        assert iou(masks[1], masks[w]) > 0.85, w
        assert abs(masks[w].sum() / masks[1].sum() - 1) < 0.1, w


@pytest.mark.parametrize('width', [1, 2, 20])
def test_a_drawn_circle_is_the_built_in_circle(tmp_path, width):
    pat = P.resolve(save(tmp_path, f'circle{width}', circle(width)))
    for size in (96, 256):
        assert iou(pat.ink(size), P.PATTERNS['circle'].ink(size)) > 0.85, size


@pytest.mark.parametrize('width', [1, 3, 20])
def test_strokes_as_wide_as_the_built_ins(tmp_path, width):
    # a horizontal line, measured as test_sim_patterns measures the built-in 'line'
    pat = P.resolve(save(tmp_path, f'line{width}', hline(width)))
    for size in (64, 96, 256, 512):
        ink, builtin = pat.ink(size), P.PATTERNS['line'].ink(size)
        rows = ink.any(axis=1).sum()
        assert abs(rows * P.BOARD_SIZE / size - P.STROKE_WIDTH) <= P.BOARD_SIZE / size, size
        assert rows == pytest.approx(builtin.any(axis=1).sum(), abs=1), size
        assert ink.sum() == pytest.approx(builtin.sum(), rel=0.1), size


def test_any_input_size_gives_the_same_pattern(tmp_path):
    small = P.resolve(save(tmp_path, 'small', star(2, size=160))).ink(256)
    large = P.resolve(save(tmp_path, 'large', star(8, size=2048))).ink(256)
    assert iou(small, large) > 0.85


def test_skeletonize_gives_a_one_pixel_centre_line_without_spurs():
    bar = np.zeros((40, 120), bool)
    bar[10:31, 10:110] = True
    rng = np.random.default_rng(0)          # a ragged edge, as a marker leaves it
    for col in range(10, 110):
        bar[10:10 + rng.integers(0, 3), col] = False
        bar[31 - rng.integers(0, 3):31, col] = False
        bar[31:31 + rng.integers(0, 2), col] = True
    line = P.skeletonize(bar)
    rows, cols = np.nonzero(line)
    assert np.all(np.abs(rows - 20) <= 2)                 # on the middle row
    assert set(range(25, 95)) <= set(cols)                # one line, end to end
    unpruned = P.skeletonize(bar, keep=0)
    assert np.abs(unpruned.nonzero()[0] - 20).max() > 5   # unpruned, spurs reach the edge
    dot = np.zeros((30, 30), bool)
    dot[10:20, 10:20] = True
    assert 1 <= P.skeletonize(dot).sum() <= 4


def test_a_dot_is_no_drawing(tmp_path):
    img = np.full((200, 200), 255, np.uint8)
    cv2.circle(img, (100, 100), 30, 0, -1)
    with pytest.raises(ValueError, match='dot or a filled shape'):
        P.resolve(save(tmp_path, 'dot', img))


def test_the_servo_traces_a_thin_line_drawing(tmp_path):
    # 2 px strokes on a 512 px canvas: before the strokes were redrawn, the servo left
    # 0.62-0.77 of such a drawing (it was grey in the camera image, under PRR's threshold).
    # Fixed seeds: on about 2 in 100 scenes at tau 1 the servo misses a tip of this star,
    # pen- or marker-drawn alike.
    from rlp_policy_pkg.episodes import run_episodes
    from rlp_policy_pkg.policies import ServoPolicy
    path = save(tmp_path, 'star2', star(2))
    for tau in (0.0, 1.0):
        episodes = run_episodes(ServoPolicy(), [(path, 0, seed) for seed in range(8)], tau,
                                num_envs=8)
        remaining = [e.remaining_gt for e in episodes]
        assert max(remaining) < 0.1 and np.mean(remaining) < 0.05, (tau, remaining)
        assert min(e.length for e in episodes) > 50     # traced, not ended for want of ink
