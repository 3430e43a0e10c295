"""PRR on the simulator's frames: its fast renderer at tau = 1 (100 seeded scenes) and
pybullet's camera, with the dot at known places.

Ground truth for the fast renderer is the board homography (the board and dot outlines
drawn 4x supersampled, as synthetic.Scene does); for pybullet it is the segmentation mask
of a one-sample-per-pixel render. Pixels on an outline are partly both, so "false" means
more than one pixel away from the true region.
"""
import pathlib
import sys

import cv2
import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'rlp_perception_pkg'))
sys.path.insert(0, str(REPO / 'rlp_sim_pkg'))

from rlp_perception_pkg import synthetic  # noqa: E402
from rlp_perception_pkg.prr import PRR, plane_mask  # noqa: E402
from rlp_sim_pkg import patterns  # noqa: E402
from rlp_sim_pkg.fast_renderer import FastRenderer  # noqa: E402
from rlp_sim_pkg.pybullet_scene import camera_image  # noqa: E402
from rlp_sim_pkg.scene import sample_scene  # noqa: E402
from rlp_sim_pkg.world import World  # noqa: E402


def grow(mask, px=1):
    return cv2.dilate(mask.astype(np.uint8), np.ones((2 * px + 1,) * 2, np.uint8)) > 0


def shrink(mask, px=2):
    return cv2.erode(mask.astype(np.uint8), np.ones((2 * px + 1,) * 2, np.uint8)) > 0


def outside(a, b):
    """How many pixels of mask a are not in mask b."""
    return int(np.count_nonzero((a > 0) & ~(b > 0)))


def truth(scene):
    """Ground truth drawer of a sim scene: the same homography in synthetic.Scene."""
    return synthetic.Scene(size=(scene.height, scene.width), homography=scene.board_homography())


@pytest.mark.parametrize('block', range(4))
def test_fast_renderer_tau1_no_false_plane_or_laser_pixels(block):
    for seed in range(25 * block, 25 * block + 25):
        pattern = patterns.LEARNED[seed % len(patterns.LEARNED)]
        scene = sample_scene(seed, 1.0, pattern)
        render, gt = FastRenderer(scene).render, truth(scene)
        first = render(scene.laser_start)
        plane = plane_mask(first)
        assert outside(plane, grow(gt.board_mask())) == 0, f'seed {seed}: false plane pixels'
        assert outside(shrink(gt.board_mask()), plane) == 0, f'seed {seed}: board missed'

        prr = PRR()
        prr.reset(first)
        laser0 = prr.laser
        assert np.count_nonzero(laser0) > 0, f'seed {seed}: start dot missed'
        assert outside(laser0, grow(gt.dot_mask(scene.laser_start))) == 0, f'seed {seed}'

        hit = np.random.default_rng(seed).uniform(-0.2, 0.2, 2)
        r = prr.step(render(hit))
        assert r.laser_px > 0, f'seed {seed}: dot missed'
        assert outside(r.laser, grow(gt.dot_mask(hit))) == 0, f'seed {seed}: false laser'
        np.testing.assert_allclose(r.centroid, gt.dot_pixel(hit), atol=0.75)
        assert prr.step(render(None)).laser_px == 0, f'seed {seed}: laser without a dot'


def test_fast_renderer_pattern_removed_exactly_under_the_dot_and_dot_repainted():
    scene = sample_scene(11, 1.0, 'circle')
    render = FastRenderer(scene).render
    radius = 0.18 - 0.01
    on_pattern = [scene.texture_offset + radius * np.array([np.cos(a), np.sin(a)])
                  for a in np.linspace(0, 2 * np.pi, 7)[:-1] + scene.texture_rotation]
    first = render(None)           # the laser is off when an episode starts
    prr = PRR()
    prr.reset(first)
    pattern0 = prr.pattern > 0
    board = first[prr.plane > 0].max(axis=0)          # white
    lasers = []
    for hit in on_pattern:
        frame = render(hit)
        r = prr.step(frame)
        lasers.append(r.laser > 0)
        assert r.overlap_px > 0
        assert np.array_equal(r.image[lasers[-1]], frame[lasers[-1]])   # repainted
    past = np.any(lasers[:-1], axis=0) & ~lasers[-1]
    assert np.all(r.image[past] == board)                               # reduced
    untouched = ~np.any(lasers, axis=0)
    assert np.array_equal(r.image[untouched], first[untouched])         # nothing else
    assert np.array_equal(prr.pattern > 0, pattern0 & untouched)
    assert r.remaining_px == np.count_nonzero(pattern0 & untouched)


def test_fast_renderer_red_patch_on_the_background_is_ignored():
    scene = sample_scene(4, 1.0, 'lemniscate')
    render, gt = FastRenderer(scene).render, truth(scene)
    far = ~grow(gt.board_mask(min_coverage=0), 3)
    y0, x0 = next((y, x) for y in range(0, 88, 4) for x in range(0, 88, 4)
                  if far[y:y + 8, x:x + 8].all())
    patch = np.zeros(far.shape, bool)
    patch[y0:y0 + 8, x0:x0 + 8] = True

    def with_patch(img):
        img = img.copy()
        img[patch] = (220, 30, 25)
        return img

    prr = PRR()
    prr.reset(with_patch(render(scene.laser_start)))
    r = prr.step(with_patch(render(np.zeros(2))))
    assert np.count_nonzero(r.laser[patch]) == 0
    np.testing.assert_allclose(r.centroid, gt.dot_pixel(np.zeros(2)), atol=0.75)
    assert prr.step(with_patch(render(None))).laser_px == 0


@pytest.fixture(scope='module')
def pybullet_world():
    world = World(renderer='pybullet')
    yield world
    world.close()


@pytest.mark.parametrize('seed', [0, 3])
def test_pybullet_camera_frames(pybullet_world, seed):
    world = pybullet_world
    world.reset(seed=seed, tau=1.0, pattern='circle')
    scene, bodies = world.scene, world.bodies

    def shot(hit):
        """sim_node's frame, and the segmentation of a plain render as ground truth."""
        frame = world.render(None if hit is None else scene.plane_to_world(hit))
        return frame, camera_image(world.client, scene, segmentation=True)[1]

    first, seg = shot(None)
    board = seg == bodies.board
    plane = plane_mask(first)
    assert outside(plane, grow(board)) == 0
    assert outside(shrink(board), plane) == 0

    prr = PRR()
    prr.reset(first)
    frame, seg = shot(np.array([0.05, -0.05]))
    r = prr.step(frame)
    dot = seg == bodies.dot
    assert r.laser_px > 0
    assert outside(r.laser, grow(dot)) == 0
    assert np.array_equal(r.image[r.laser > 0], frame[r.laser > 0])
    off = prr.step(shot(None)[0])
    assert off.laser_px == 0
    # The first dot's pixels took the board's colour.
    assert np.all(off.image[r.laser > 0] == first[plane > 0].max(axis=0))
