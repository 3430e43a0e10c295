"""PRR (Algorithm 1) on synthetic fast-render frames with the dot at known places."""
import pathlib
import sys

import cv2
import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_perception_pkg'))

from rlp_perception_pkg import synthetic  # noqa: E402
from rlp_perception_pkg.prr import PRR, BatchPRR, plane_mask  # noqa: E402

START = (-0.15, 0.15)       # the initial laser point, board coordinates (m)
ON_CIRCLE = (0.12, 0.0)     # on the circle pattern of radius 0.12 m
ON_CIRCLE_2 = (0.0, 0.12)


def outside(a, b):
    """How many pixels of mask a are not in mask b."""
    return int(np.count_nonzero((a > 0) & ~(b > 0)))


def is_subset(a, b):
    return outside(a, b) == 0


def interior(mask, rim=2):
    return cv2.erode(mask.astype(np.uint8), np.ones((2 * rim + 1,) * 2, np.uint8)) > 0


def test_pattern_removed_exactly_under_the_dot_and_the_dot_repainted():
    scene = synthetic.random_scene(5, tau=1.0)
    first = scene.render(dot_uv=START)
    prr = PRR()
    assert np.array_equal(prr.reset(first), first)
    laser0 = prr.laser.copy()
    pattern0 = prr.pattern.copy()
    assert prr.pattern_px > 100

    r1 = prr.step(scene.render(dot_uv=ON_CIRCLE))
    r2 = prr.step(scene.render(dot_uv=ON_CIRCLE_2))
    frame2 = scene.render(dot_uv=ON_CIRCLE_2)
    board = prr.board_colour
    l0, l1, l2 = laser0 > 0, r1.laser > 0, r2.laser > 0

    # The dot at t+1 is repainted from frame t+1 ...
    assert np.array_equal(r2.image[l2], frame2[l2])
    # ... the dots before it are reduced to the board colour ...
    assert np.all(r2.image[(l0 | l1) & ~l2] == board)
    # ... and nothing else changed since the first frame.
    untouched = ~(l0 | l1 | l2)
    assert np.array_equal(r2.image[untouched], first[untouched])

    # The pattern lost exactly the pixels under the laser masks.
    assert r1.overlap_px == np.count_nonzero(pattern0 & r1.laser) > 0
    assert r2.overlap_px > 0
    assert np.array_equal(prr.pattern > 0, (pattern0 > 0) & ~l1 & ~l2)
    assert r2.remaining_px == np.count_nonzero(prr.pattern) == r2.pattern_px - r1.overlap_px \
        - r2.overlap_px

    # The laser mask is the dot, and its centroid is where the dot was drawn.
    assert is_subset(r2.laser, scene.dot_mask(ON_CIRCLE_2, min_coverage=0))
    assert np.count_nonzero(scene.dot_mask(ON_CIRCLE_2, min_coverage=0.9) & ~l2) == 0
    np.testing.assert_allclose(r2.centroid, scene.dot_pixel(ON_CIRCLE_2), atol=0.5)


def test_a_red_patch_outside_the_board_is_ignored():
    scene = synthetic.random_scene(7, tau=1.0)
    patch = (2, 2, 14, 14)
    prr = PRR()
    prr.reset(scene.render(dot_uv=START, red_patch=patch))
    r = prr.step(scene.render(dot_uv=ON_CIRCLE, red_patch=patch))
    assert np.count_nonzero(r.laser[2:14, 2:14]) == 0
    assert is_subset(r.laser, scene.dot_mask(ON_CIRCLE, min_coverage=0))
    np.testing.assert_allclose(r.centroid, scene.dot_pixel(ON_CIRCLE), atol=0.5)
    # The patch stays in I_reduce as the background it is, not repainted or reduced.
    assert np.array_equal(r.image[2:14, 2:14], scene.render(red_patch=patch)[2:14, 2:14])

    # With the dot off the board, only the patch is red: no laser on the plane.
    off = prr.step(scene.render(dot_xy=(90.0, 90.0), red_patch=patch))
    assert off.laser_px == 0 and not off.laser_on_plane
    assert np.isnan(off.centroid).all()


@pytest.mark.parametrize('seed_block', range(4))
def test_colourful_backgrounds_give_no_false_plane_or_laser_pixels(seed_block):
    """100 seeded synthetic scenes at tau = 1 (25 per case), the board dimmed to as low
    as 80 % white; test_perception_sim_frames.py does the same on the simulator's."""
    for seed in range(25 * seed_block, 25 * seed_block + 25):
        scene = synthetic.random_scene(seed, tau=1.0, pattern=('circle', 'lemniscate')[seed % 2])
        first = scene.render(dot_uv=START)
        plane = plane_mask(first) > 0
        assert outside(plane, scene.board_mask(min_coverage=0)) == 0, f'seed {seed}'
        # The whole board, bar a 2-pixel rim (blurred into the background), is on the plane.
        assert outside(interior(scene.board_mask()), plane) == 0, f'seed {seed}'

        prr = PRR()
        prr.reset(first)
        assert outside(prr.laser, scene.dot_mask(START, 0)) == 0, f'seed {seed}'
        dot = tuple(np.random.default_rng(seed).uniform(-0.2, 0.2, 2))
        r = prr.step(scene.render(dot_uv=dot))
        assert r.laser_px > 0, f'seed {seed}'
        assert outside(r.laser, scene.dot_mask(dot, min_coverage=0)) == 0, f'seed {seed}'
        assert prr.step(scene.render()).laser_px == 0, f'seed {seed}'


def test_batched_equals_single():
    n, steps = 6, 12
    rng = np.random.default_rng(1)
    scenes = [synthetic.random_scene(s, tau=1.0, pattern=('circle', 'lemniscate')[s % 2])
              for s in range(n)]
    singles = [PRR() for _ in range(n)]
    batch = BatchPRR(n)
    firsts = np.stack([s.render(dot_uv=START) for s in scenes])
    batch_first = batch.reset(firsts)
    for i in range(n):
        assert np.array_equal(singles[i].reset(firsts[i]), batch_first[i])
    for t in range(steps):
        frames = np.stack([s.render(dot_uv=tuple(rng.uniform(-0.2, 0.2, 2))) for s in scenes])
        if t == steps // 2:  # one env starts a new episode mid-batch
            frames[2] = scenes[2].render(dot_uv=START)
            assert np.array_equal(batch.reset(frames[2:3], [2])[0], singles[2].reset(frames[2]))
            frames[2] = scenes[2].render(dot_uv=ON_CIRCLE)
        b = batch.step(frames)
        for i in range(n):
            s = singles[i].step(frames[i])
            assert np.array_equal(b.image[i], s.image)
            assert np.array_equal(b.laser[i], s.laser)
            assert (b.laser_px[i], b.overlap_px[i], b.remaining_px[i], b.pattern_px[i]) == (
                s.laser_px, s.overlap_px, s.remaining_px, s.pattern_px)
            np.testing.assert_array_equal(b.centroid[i], s.centroid)


def test_results_are_not_overwritten_by_later_steps():
    scene = synthetic.random_scene(3, tau=0.0)
    prr = PRR()
    prr.reset(scene.render(dot_uv=START))
    r1 = prr.step(scene.render(dot_uv=ON_CIRCLE))
    image, laser = r1.image.copy(), r1.laser.copy()
    prr.step(scene.render(dot_uv=ON_CIRCLE_2))
    prr.reset(scene.render(dot_uv=ON_CIRCLE_2))
    assert np.array_equal(r1.image, image) and np.array_equal(r1.laser, laser)


def test_bad_frames_are_refused():
    prr = PRR()
    frame = synthetic.random_scene(0, tau=0.0).render(dot_uv=START)
    with pytest.raises(RuntimeError):
        prr.step(frame)
    with pytest.raises(ValueError):
        prr.reset(frame[:, :, :2])
    with pytest.raises(ValueError):
        prr.reset(frame.astype(np.float32))
    with pytest.raises(ValueError):
        prr.reset(cv2.resize(frame, (64, 64)))


def test_no_board_gives_an_empty_plane():
    rng = np.random.default_rng(0)
    frame = synthetic.perlin_background(rng, (96, 96))
    assert np.count_nonzero(plane_mask(frame)) == 0
    prr = PRR()
    prr.reset(frame)
    assert prr.step(frame).laser_px == 0
