"""The world: randomized scenes, pybullet vs the numpy fast path, both renderers, ground truth."""
import pathlib
import sys

import cv2
import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_sim_pkg'))

from rlp_description import kinematics as K  # noqa: E402
from rlp_sim_pkg.geometry import world_to_base  # noqa: E402
from rlp_sim_pkg import scene as S  # noqa: E402
from rlp_sim_pkg.batched_world import BatchedWorld  # noqa: E402
from rlp_sim_pkg.fast_renderer import (  # noqa: E402
    SUPERSAMPLE, FastRenderer, _supersampled, dot_outlines)
from rlp_sim_pkg.patterns import BOARD_SIZE, PATTERNS  # noqa: E402
from rlp_sim_pkg.pybullet_scene import camera_image  # noqa: E402
from rlp_sim_pkg.state import STATE_DIM  # noqa: E402
from rlp_sim_pkg.textures import BOARD_TEXTURE_PX, texture_to_plane  # noqa: E402
from rlp_sim_pkg.world import World  # noqa: E402


@pytest.fixture(scope='module')
def world():
    with World() as w:
        yield w


def red(img):
    return (img[..., 0] > 200) & (img[..., 1] < 60) & (img[..., 2] < 60)


def aim(scene, xy):
    """Joint angles that put the beam on plane point xy."""
    return K.inverse(world_to_base(scene.plane_to_world(np.asarray(xy, float)),
                                     scene.base_position, scene.base_yaw))


# ---- scenes -------------------------------------------------------------------------------
def test_same_seed_and_tau_same_scene_bit_for_bit():
    a, b = S.sample_scene(11, 0.7, 'raspberry'), S.sample_scene(11, 0.7, 'raspberry')
    for field in ('base_position', 'camera_position', 'camera_rpy', 'board_position',
                  'board_angles', 'texture_offset', 'laser_start'):
        assert np.array_equal(getattr(a, field), getattr(b, field))
    assert a.background == b.background and a.base_yaw == b.base_yaw
    assert np.array_equal(FastRenderer(a).base, FastRenderer(b).base)
    c = S.sample_scene(12, 0.7, 'raspberry')
    assert not np.array_equal(a.board_position, c.board_position)


def test_tau_zero_is_the_nominal_scene():
    s = S.sample_scene(5, 0.0)
    assert np.array_equal(s.board_position, S.BOARD_CENTRE)
    assert np.array_equal(s.camera_position, S.CAMERA_POSITION)
    assert np.array_equal(s.laser_start, S.LASER_START)
    assert s.base_yaw == 0 and s.texture_rotation == 0 and not np.any(s.camera_rpy)
    assert s.background == S.FIXED_BACKGROUND
    assert np.array_equal(FastRenderer(s).base, FastRenderer(S.sample_scene(6, 0.0)).base)
    uv, _ = s.project(S.BOARD_CENTRE)
    assert np.allclose(uv, [48, 47])          # camera looks at the board centre
    width = np.ptp(s.project(s.board_corners())[0][:, 0])
    assert 45 < width < 65                    # the board spans about 55 px


def test_randomization_ranges_and_board_in_view():
    deg = np.radians
    for seed in range(300):
        s = S.sample_scene(seed, 1.0)
        assert np.all(np.abs(s.base_position - S.BASE_POSITION) <= 0.05)
        assert abs(s.base_yaw) <= deg(10) and np.all(np.abs(s.camera_rpy) <= deg(5))
        assert np.all(np.abs(s.camera_position - S.CAMERA_POSITION) <= 0.05)
        assert np.all(np.abs(s.board_position - S.BOARD_CENTRE) <= 0.05)
        assert np.all(np.abs(s.board_angles) <= deg(15))
        assert np.all(np.abs(s.texture_offset) <= 0.04) and abs(s.texture_rotation) <= np.pi
        assert np.all(np.abs(s.laser_start - S.LASER_START) <= 0.05)
        uv, depth = s.project(s.board_corners())
        assert np.all(depth > 0) and np.all(uv >= -0.5) and np.all(uv <= 95.5)
        assert K.within_limits(*s.initial_joints())
    half = S.sample_scene(3, 0.5)
    assert np.all(np.abs(half.board_angles) <= deg(7.5))


def test_draws_with_a_corner_out_of_view_are_drawn_again():
    redrawn = []
    for seed in range(300):
        try:
            S.sample_scene(seed, 1.0, max_draws=1)
        except RuntimeError:
            redrawn.append(seed)
    assert 0 < len(redrawn) < 30                  # about 2 % of draws at tau = 1
    for seed in redrawn[:3]:
        assert S.sample_scene(seed, 1.0).valid()


# ---- renderers ----------------------------------------------------------------------------
def fast_board_mask(scene):
    k = SUPERSAMPLE
    m = _supersampled(scene.board_homography(), k) @ texture_to_plane(BOARD_TEXTURE_PX, BOARD_SIZE)
    big = cv2.warpPerspective(np.full((BOARD_TEXTURE_PX,) * 2, 255, np.uint8), m,
                              (scene.width * k, scene.height * k), flags=cv2.INTER_LINEAR)
    return cv2.resize((big >= 128).astype(np.float32), (scene.width, scene.height),
                      interpolation=cv2.INTER_AREA) >= 0.5


def iou(a, b):
    return (a & b).sum() / max((a | b).sum(), 1)


def test_two_renderers_draw_the_same_scene(world):
    rng = np.random.default_rng(0)
    names = list(PATTERNS)
    board_iou, pattern_iou, dot_err, grey_err = [], [], [], []
    for i in range(50):
        world.reset(seed=1000 + i, tau=1.0, pattern=names[i % len(names)])
        world.robot.reset_joints(*aim(world.scene, rng.uniform(-0.2, 0.2, 2)))
        world.laser = True
        frame = world._frame()
        pb = world.render(world.scene.plane_to_world(frame.hit))
        seg = camera_image(world.client, world.scene, segmentation=True)[1]
        fast = FastRenderer(world.scene, world.pattern).render(frame.hit)
        grey_err.append(np.abs(pb.astype(int) - fast.astype(int)).mean())
        b_pb = (seg == world.bodies.board) | (seg == world.bodies.dot)
        b_fast = fast_board_mask(world.scene)
        ink = [b & (cv2.cvtColor(im, cv2.COLOR_RGB2GRAY) < 128) & ~red(im)
               for b, im in ((b_pb, pb), (b_fast, fast))]
        dots = [np.argwhere(red(im)).mean(axis=0) for im in (pb, fast)]
        board_iou.append(iou(b_pb, b_fast))
        pattern_iou.append(iou(*ink))
        dot_err.append(np.linalg.norm(dots[0] - dots[1]))
    print(f'renderer agreement over 50 scenes at tau=1: board IoU min {min(board_iou):.3f} '
          f'mean {np.mean(board_iou):.3f}; pattern IoU min {min(pattern_iou):.3f} '
          f'mean {np.mean(pattern_iou):.3f}; dot centroid error max {max(dot_err):.2f} px '
          f'mean {np.mean(dot_err):.2f} px; mean |difference| max {max(grey_err):.2f} of 255')
    assert min(board_iou) >= 0.95
    assert min(pattern_iou) >= 0.8
    assert max(dot_err) <= 1.0
    # Both supersample the static picture; one sample per pixel gave 2.3 to 3.0 here.
    assert max(grey_err) <= 1.0


def test_dot_covers_its_true_area_in_both_renderers(world):
    """The 1.5 cm dot: pixels whose centres it covers, about its projected area in both.

    (cv2.fillPoly, which the fast renderer used before, painted 1.9 times the area; a
    policy trained on those dots failed on pybullet's.)
    """
    rng = np.random.default_rng(1)
    true_px, fast_px, pb_px = [], [], []
    for i in range(40):
        world.reset(seed=2000 + i, tau=float(i % 2), pattern='circle')
        fast = FastRenderer(world.scene, world.pattern)
        for hit in rng.uniform(-0.15, 0.15, (4, 2)):
            outline = dot_outlines(fast.homography[None], hit[None])[0]
            true_px.append(cv2.contourArea(outline.astype(np.float32)))
            fast_px.append(red(fast.render(hit)).sum())
            pb_px.append(red(world.render(world.scene.plane_to_world(hit))).sum())
    true_px, fast_px, pb_px = map(np.mean, (true_px, fast_px, pb_px))
    print(f'dot area: projected {true_px:.2f} px, fast renderer {fast_px:.2f} px, '
          f'pybullet {pb_px:.2f} px (160 dots)')
    assert abs(fast_px / true_px - 1) <= 0.1
    assert abs(pb_px / true_px - 1) <= 0.25


def test_laser_off_no_red_and_beam_off_board_no_dot(world):
    f = world.reset(seed=2, tau=1.0, pattern='circle')
    assert not f.laser and np.all(np.isnan(f.hit)) and not red(f.image).any()
    f = world.step(laser=True)
    assert red(f.image).sum() >= 4 and np.all(np.abs(f.hit) <= BOARD_SIZE / 2)
    f = world.step(laser=False)
    assert not red(f.image).any()
    # aim well beside the board: no dot, NaN hit
    world.robot.reset_joints(*aim(world.scene, [0.45, 0.0]))
    f = world.step(laser=True)
    assert np.all(np.isnan(f.hit)) and not red(f.image).any()


# ---- the fast path against pybullet -------------------------------------------------------
def test_numpy_motion_and_hits_track_pybullet():
    seeds, patterns = [21, 22, 23], ['circle', 'spark', 'line']
    bw = BatchedWorld(3)
    out = bw.reset(seeds, 1.0, patterns)
    worlds = [World(renderer='fast') for _ in seeds]
    frames = [w.reset(s, 1.0, p) for w, s, p in zip(worlds, seeds, patterns)]
    assert np.array_equal(out.frames[0], frames[0].image.transpose(2, 0, 1))
    rng = np.random.default_rng(4)
    worst_q, worst_hit = 0.0, 0.0
    try:
        for t in range(60):
            # small moves mostly, a big jump (velocity-limited) every 15 frames
            step = 0.6 if t % 15 == 0 else 0.02
            targets = out.joints + rng.uniform(-step, step, (3, 2))
            out = bw.step(targets, laser=t % 7 != 0)
            frames = [w.step(targets[i], t % 7 != 0) for i, w in enumerate(worlds)]
            q_pb = np.stack([f.joints for f in frames])
            worst_q = max(worst_q, np.abs(q_pb - out.joints).max())
            bw.q = q_pb.copy()            # keep both on one trajectory; errors don't compound
            out.joints[:] = q_pb
            for i, f in enumerate(frames):
                assert np.isnan(f.hit).all() == np.isnan(out.hits[i]).all() or \
                    np.min(np.abs(np.abs(f.hit) - BOARD_SIZE / 2)) < 2e-3
                if not np.isnan(f.hit).any() and not np.isnan(out.hits[i]).any():
                    worst_hit = max(worst_hit, np.abs(f.hit - out.hits[i]).max())
                assert np.allclose(out.states[i, 4:22], f.state[4:22])
    finally:
        for w in worlds:
            w.close()
    print(f'numpy motion vs pybullet: max joint error {worst_q:.2e} rad per frame, '
          f'max hit error {worst_hit:.2e} m')
    assert worst_q < 1e-3
    assert worst_hit < 1e-3


# ---- ground truth and state ---------------------------------------------------------------
def test_tracing_the_pattern_covers_it_and_hits_follow():
    bw = BatchedWorld(1)
    bw.reset([0], 0.0, 'circle')
    scene = bw.scenes[0]
    circle = PATTERNS['circle'].strokes[0][::6]          # ~240 points, 4.5 mm apart
    targets = np.stack(aim(scene, circle), axis=-1)
    out = bw.step(targets[0], laser=False)
    for _ in range(10):                                   # get there with the laser off
        out = bw.step(targets[0], laser=False)
    assert out.remaining[0] == 1.0
    errors, remaining = [], []
    for tgt, xy in zip(targets, circle):
        out = bw.step(tgt, laser=True)
        errors.append(np.linalg.norm(out.hits[0] - xy))
        remaining.append(out.remaining[0])
    assert max(errors) < 0.005                            # the dot lags its target < 5 mm
    assert np.all(np.diff(remaining) <= 0) and remaining[-1] < 0.02
    assert remaining[len(remaining) // 2] == pytest.approx(0.5, abs=0.1)


def test_coverage_counts_exactly_the_pattern_texels_under_the_dots():
    from rlp_sim_pkg.ground_truth import GRID_PX, Coverage
    scene = S.sample_scene(3, 1.0, 'starfish2')
    cov = Coverage(PATTERNS['starfish2'], scene)
    ink = PATTERNS['starfish2'].ink(GRID_PX, BOARD_SIZE, scene.texture_offset,
                                    scene.texture_rotation)
    centres = (np.stack(np.meshgrid(np.arange(GRID_PX), np.arange(GRID_PX)), -1) + 0.5) \
        * (BOARD_SIZE / GRID_PX) - BOARD_SIZE / 2
    centres[..., 1] *= -1                              # rows run down, y runs up
    covered = np.zeros_like(ink)
    for xy in np.random.default_rng(5).uniform(-0.25, 0.25, (40, 2)):
        cov.cover(xy)
        covered |= np.linalg.norm(centres - xy, axis=-1) <= S.DOT_RADIUS
        assert cov.left == np.count_nonzero(ink & ~covered)
    assert cov.remaining == pytest.approx(np.count_nonzero(ink & ~covered) / ink.sum())


def test_privileged_state_layout(world):
    f = world.reset(seed=9, tau=1.0, pattern='bean')
    f = world.step(laser=True)
    s = world.scene
    assert f.state.shape == (STATE_DIM,)
    assert np.array_equal(f.state[:2], f.joints) and np.array_equal(f.state[2:4], f.velocities)
    assert np.allclose(f.state[4:8], [*s.base_position, s.base_yaw])
    assert np.allclose(f.state[8:14], [*s.camera_position, *s.camera_rpy])
    assert np.allclose(f.state[14:19], [*s.board_position, *s.board_angles])
    assert np.allclose(f.state[19:22], [*s.texture_offset, s.texture_rotation])
    # pybullet's ray test hits the 0.2 mm thick board box: agreement to 0.2 mm
    assert np.allclose(f.state[22:25], s.plane_to_world(f.hit), atol=2e-4)


def test_batched_api_shapes_partial_reset_and_pybullet_path():
    bw = BatchedWorld(4)
    out = bw.reset(seeds=[1, 2, 3, 4], taus=[0, 0.5, 1, 1], patterns=['circle', 'eye',
                   'superformula:m=5,n1=2,n2=7,n3=7', 'spiral1'])
    assert out.frames.shape == (4, 3, 96, 96) and out.frames.dtype == np.uint8
    assert out.states.shape == (4, STATE_DIM) and out.hits.shape == (4, 2)
    assert np.all(out.remaining == 1) and np.all(out.index == 0)
    first = out.frames.copy()
    for _ in range(3):
        out = bw.step(out.joints, laser=[True, False, True, False])
    assert red(out.frames[0].transpose(1, 2, 0)).any()
    assert not red(out.frames[1].transpose(1, 2, 0)).any()
    out = bw.reset([2], 0.5, 'eye', indices=[1])
    assert list(out.index) == [3, 0, 3, 3]
    assert np.array_equal(out.frames[1], first[1])        # same seed, same first image
    with pytest.raises(ValueError):
        bw.reset([1, 2], 0.0, 'circle')                   # 2 seeds for 4 worlds
    with pytest.raises(ValueError):
        bw.reset(range(4), 0.0, 'no_such_pattern')
    with BatchedWorld(2, renderer='pybullet') as pbw:
        o = pbw.reset([1, 2], 1.0, 'circle')
        o = pbw.step(o.joints, True)
        assert o.frames.shape == (2, 3, 96, 96) and red(o.frames[0].transpose(1, 2, 0)).any()
