"""The 20 patterns of the paper and user shapes: geometry, rasterization, the CLI."""
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_sim_pkg'))

from rlp_sim_pkg import patterns as P  # noqa: E402
from rlp_sim_pkg import patterns_cli  # noqa: E402

ALL = list(P.PATTERNS)


def test_twenty_patterns_fifteen_learned():
    assert len(P.LEARNED) == 15 and len(P.UNLEARNED) == 5
    assert P.LEARNED[:3] == ('circle', 'double_circle', 'lemniscate')
    assert P.UNLEARNED == ('line', 'eye', 'concave_star', 'bean', 'spark')


@pytest.mark.parametrize('name', ALL)
def test_inside_circle_and_not_degenerate(name):
    pat = P.PATTERNS[name]
    for s in pat.strokes:
        assert s.ndim == 2 and s.shape[1] == 2 and np.all(np.isfinite(s))
        r = np.hypot(s[:, 0], s[:, 1])
        assert r.max() <= P.FIT_RADIUS + 1e-12            # centre line + half stroke <= 0.18
        seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
        assert seg.sum() > 0.3                             # a real curve, metres of stroke
        if len(s) > 2:
            assert seg.max() < 0.005                       # smooth polyline, no jumps
    assert max(np.hypot(s[:, 0], s[:, 1]).max() for s in pat.strokes) >= 0.99 * P.FIT_RADIUS
    ink = pat.ink(400)
    yy, xx = np.mgrid[:400, :400]
    rr = np.hypot(xx - 199.5, yy - 199.5) * (P.BOARD_SIZE / 400)
    assert ink.sum() > 1000 and not ink[rr > P.CIRCLE_DIAMETER / 2 + 0.003].any()


@pytest.mark.parametrize('name', ALL)
def test_closed_patterns_close(name):
    pat = P.PATTERNS[name]
    expect_open = name in ('spiral1', 'spiral2', 'archimedes_spiral', 'line')
    assert pat.closed == (not expect_open)
    for s in pat.strokes:
        gap = np.linalg.norm(s[-1] - s[0])
        assert (gap < 1e-12) if pat.closed else (gap > 0.05)


def winding_turns(s):
    ang = np.unwrap(np.arctan2(s[:, 1], s[:, 0]))
    return abs(ang[-1] - ang[0]) / (2 * np.pi)


@pytest.mark.parametrize('name, turns', [('spiral1', 2), ('spiral2', 2),
                                         ('archimedes_spiral', 3)])
def test_spirals_turns_and_grow(name, turns):
    s = P.PATTERNS[name].strokes[0]
    assert winding_turns(s[1:]) == pytest.approx(turns, abs=0.01)
    r = np.hypot(s[:, 0], s[:, 1])
    # the radius after each full turn grows (a spiral, not a closed loop)
    ang = np.abs(np.unwrap(np.arctan2(s[1:, 1], s[1:, 0])) - np.arctan2(s[1, 1], s[1, 0]))
    per_turn = [r[1 + np.argmin(np.abs(ang - 2 * np.pi * k))] for k in range(turns + 1)]
    assert np.all(np.diff(per_turn) > 0.02)


@pytest.mark.parametrize('name', ['modified_rose1', 'modified_rose2'])
def test_roses_have_ten_petals(name):
    # rho = cos(2.5 phi): k = 5/2 has 2 * 5 = 10 petals, closing after 2 turns
    s = P.PATTERNS[name].strokes[0][:-1]                   # closed: drop the repeated point
    r = np.hypot(s[:, 0], s[:, 1])
    rr = np.r_[r[-1], r, r[0]]
    tips = np.nonzero((rr[1:-1] > rr[:-2]) & (rr[1:-1] >= rr[2:]) & (r > 0.5 * r.max()))[0]
    assert len(tips) == 10
    ang = np.sort(np.mod(np.arctan2(s[tips, 1], s[tips, 0]), 2 * np.pi))
    assert np.min(np.diff(np.r_[ang, ang[0] + 2 * np.pi])) > 0.5   # ten distinct directions
    assert P.PATTERNS[name].turns == 2


def test_superformula_patterns_follow_their_lobes():
    for name, lobes in [('raspberry', 5), ('starfish1', 5), ('equisetum_stem', 7),
                        ('nuphar_luteum', 3), ('spark', 6), ('concave_star', 5)]:
        s = P.PATTERNS[name].strokes[0][:-1]
        r = np.hypot(s[:, 0], s[:, 1])
        rr = np.r_[r[-1], r, r[0]]
        tips = np.sum((rr[1:-1] > rr[:-2]) & (rr[1:-1] >= rr[2:]) & (r > 0.9 * r.max()))
        assert tips == lobes, name


def test_raster_any_resolution_and_transform():
    pat = P.PATTERNS['line']
    for size, tol_px in ((64, 2), (96, 2), (333, 1), (512, 1), (1024, 1)):
        ink = pat.ink(size)
        rows = np.nonzero(ink.any(axis=1))[0]
        width_m = (rows.max() - rows.min() + 1) * P.BOARD_SIZE / size
        assert abs(width_m - P.STROKE_WIDTH) <= tol_px * P.BOARD_SIZE / size + 1e-9
    # a quarter turn makes the horizontal line vertical; an offset moves it
    ink = pat.ink(200, rotation=np.pi / 2, offset=(0.04, 0.0))
    cols = np.nonzero(ink.any(axis=0))[0]
    assert abs((cols.mean() + 0.5) * P.BOARD_SIZE / 200 - 0.25 - 0.04) < 0.003
    assert ink.any(axis=1).sum() > 100


def test_superformula_spec_and_errors():
    pat = P.resolve('superformula:m=5,n1=2,n2=7,n3=7')
    assert pat.closed and np.allclose(pat.strokes[0], P.PATTERNS['starfish1'].strokes[0])
    spiral = P.resolve('superformula:m=4,n1=100,n2=100,n3=100,rho=exp0.2,turns=1.5')
    assert not spiral.closed and winding_turns(spiral.strokes[0][1:]) == pytest.approx(1.5, abs=.01)
    assert P.resolve('superformula:m=2.5,n1=5,n2=5,n3=5,rho=cos').turns == 2
    for bad in ['superformula:n1=2', 'superformula:m=5,n1=2,rho=tan', 'superformula:m=5,n1=0',
                'superformula:m=5,n1=2,q=1', 'no_such_pattern', '/nonexistent.png']:
        with pytest.raises(ValueError):
            P.resolve(bad)
    with pytest.raises(ValueError, match='valid: circle, double_circle'):
        P.resolve('triangle')


def test_png_pattern_fitted_to_circle(tmp_path):
    import cv2
    img = np.full((300, 500), 230, np.uint8)               # light ground, off-centre cross
    cv2.line(img, (300, 40), (300, 260), 20, 9)
    cv2.line(img, (200, 150), (400, 150), 20, 9)
    path = tmp_path / 'cross.png'
    cv2.imwrite(str(path), img)
    pat = P.resolve(str(path))
    ink = pat.ink(400)
    yy, xx = np.nonzero(ink)
    r = np.hypot(xx - 199.5, yy - 199.5) * P.BOARD_SIZE / 400
    assert 0.17 < r.max() <= P.CIRCLE_DIAMETER / 2 + 0.003
    assert abs(xx.mean() - 199.5) < 5 and abs(yy.mean() - 199.5) < 5   # centred
    blank = tmp_path / 'blank.png'
    cv2.imwrite(str(blank), np.full((50, 50), 255, np.uint8))
    with pytest.raises(ValueError):
        P.resolve(str(blank))


def test_cli_writes_pngs_and_contact_sheet(tmp_path):
    assert patterns_cli.main(['--out', str(tmp_path), '--size', '128']) == 0
    names = {p.stem for p in tmp_path.glob('*.png')}
    assert names == set(ALL) | {'contact_sheet'}
    import cv2
    assert cv2.imread(str(tmp_path / 'circle.png')).shape[:2] == (128, 128)
    assert patterns_cli.main(['--out', str(tmp_path), '--pattern', 'nope']) == 2
