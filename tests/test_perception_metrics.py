"""Remaining ratio (eq 25), laser path and Hausdorff distance."""
import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_perception_pkg'))

from rlp_perception_pkg import synthetic  # noqa: E402
from rlp_perception_pkg.metrics import (LaserPath, hausdorff_distance, mask_points,  # noqa: E402
                                        remaining_ratio)
from rlp_perception_pkg.prr import PRR  # noqa: E402


def test_remaining_ratio_from_counts_and_masks():
    assert remaining_ratio(25, 100) == 0.25
    original = np.zeros((4, 4), np.uint8)
    original[0] = 255
    remaining = original.copy()
    remaining[0, :3] = 0
    assert remaining_ratio(remaining, original) == 0.25
    assert remaining_ratio(0, 0) == 0.0


def test_hausdorff_is_symmetric_max_in_pixels():
    pattern = np.array([[0.0, 0.0], [10.0, 0.0]])
    path = np.array([[0.0, 1.0]])
    # pattern -> path: (10, 0) is sqrt(101) away; path -> pattern: 1.
    assert hausdorff_distance(pattern, path) == pytest.approx(math.sqrt(101))
    assert hausdorff_distance(path, pattern) == pytest.approx(math.sqrt(101))
    assert hausdorff_distance(pattern, pattern) == 0.0


def test_hausdorff_of_an_empty_path_is_inf():
    assert hausdorff_distance([[1.0, 2.0]], np.zeros((0, 2))) == math.inf
    assert hausdorff_distance([[1.0, 2.0]], LaserPath().points) == math.inf


def test_mask_points_are_x_y():
    mask = np.zeros((3, 5), bool)
    mask[2, 4] = True
    np.testing.assert_array_equal(mask_points(mask), [[4.0, 2.0]])


def test_path_of_an_episode_skips_frames_without_laser():
    scene = synthetic.random_scene(2, tau=0.0)
    prr, path = PRR(), LaserPath()
    prr.reset(scene.render(dot_uv=(-0.15, 0.15)))
    pattern = prr.pattern.copy()
    angles = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    for k, a in enumerate(angles):
        frame = scene.render(dot_uv=(0.12 * np.cos(a), 0.12 * np.sin(a)))
        if k == 30:
            frame = scene.render()                       # the dot is lost for a frame
        r = prr.step(frame)
        path.append(r.centroid)
    assert len(path) == 59
    # Going round the circle pattern leaves little of it and stays close to it.
    assert remaining_ratio(r.remaining_px, r.pattern_px) < 0.3
    assert hausdorff_distance(mask_points(pattern), path.points) < 3.0
    path.reset()
    assert len(path) == 0
