"""The target patterns: paper Fig. 3 (15 learned) and Fig. 11 (5 unlearned), and user shapes.

A pattern is a set of polylines in metres in plane coordinates (x right, y up as seen from
the robot, origin at the board centre), scaled so that 2 cm strokes stay inside the 0.36 m
circle (docs/design.md section 4). `Pattern.ink()` rasterizes it at any resolution, optionally
moved and turned within the plane (the texture randomization).

Rasterization uses cv2.polylines with LINE_8, i.e. anti-aliasing off: the texture is a
binary ink mask, so "pattern texels" are well defined for the ground-truth remaining ratio
and pybullet's nearest-texel sampling and the fast renderer start from the same texels.

Wherever a pattern name is accepted, `resolve()` also takes
  superformula:m=5,n1=2,n2=7,n3=7[,a=1,b=1,rho=1|exp0.2|phi|cos,turns=1]
and the path of a PNG of dark strokes on a light ground: its strokes are thinned to their
centre lines, fitted to the circle and redrawn at STROKE_WIDTH, as the built-ins are drawn.
"""
import dataclasses
import math
import os
from fractions import Fraction

import cv2
import numpy as np

CIRCLE_DIAMETER = 0.36     # m, every pattern lies within this circle
STROKE_WIDTH = 0.02        # m
BOARD_SIZE = 0.5           # m, square board
FIT_RADIUS = CIRCLE_DIAMETER / 2 - STROKE_WIDTH / 2   # centre lines end here
SAMPLES_PER_TURN = 1440
# Bounds on user input, so that no spec or file can exhaust memory or overflow (ValueError).
SUPERFORMULA_BOUNDS = {'m': (1e-3, 64.0), 'n1': (-100.0, 100.0), 'n2': (-100.0, 100.0),
                       'n3': (-100.0, 100.0), 'a': (1e-3, 100.0), 'b': (1e-3, 100.0),
                       'turns': (1e-3, 50.0)}
EXP_RHO_MAX = 2.0          # rho = exp(K phi), |K| <= 2
MAX_PNG_PIXELS = 4096 * 4096
# PNG drawings are thinned and redrawn at this scale: a stroke 32 px wide in the bitmap
WORK_STROKE_PX = 32
WORK_RADIUS_PX = WORK_STROKE_PX * FIT_RADIUS / STROKE_WIDTH


@dataclasses.dataclass(frozen=True, eq=False)
class Pattern:
    """A pattern: polylines (metres, plane coordinates) or, for PNG input, an ink bitmap."""
    name: str
    strokes: tuple = ()            # tuple of (K, 2) float arrays
    closed: bool = True
    learned: bool = False
    turns: float = 1.0             # polar angle swept / 2 pi (curves from the superformula)
    bitmap: np.ndarray = None      # bool ink mask (rows top-down) for PNG patterns
    metres_per_px: float = 0.0     # of the bitmap, centred on the board centre

    def ink(self, size_px, extent=BOARD_SIZE, offset=(0.0, 0.0), rotation=0.0):
        """Bool ink mask (size_px, size_px) of a square `extent` m wide centred on the board.

        Row 0 is the top (+y). The pattern is turned by `rotation` rad about the board centre,
        then shifted by `offset` (x, y) m.
        """
        # cv2 only draws odd stroke widths: below 16 px per stroke, draw at k times the
        # size and average back down (area >= half => ink); a bitmap is sampled the same way,
        # so a PNG's strokes come out as wide as the built-ins' at any size
        k = int(np.clip(np.ceil(16.0 / (STROKE_WIDTH * size_px / extent)), 1, 8))
        if k > 1:
            big = self.ink(size_px * k, extent, offset, rotation).astype(np.float32)
            return cv2.resize(big, (size_px, size_px), interpolation=cv2.INTER_AREA) >= 0.5
        px = size_px / extent                                # pixels per metre
        c, s = math.cos(rotation), math.sin(rotation)
        # plane (x, y) -> pixel (col, row), pixel centres at integers
        a = np.array([[px * c, -px * s, px * (offset[0] + extent / 2) - 0.5],
                      [-px * s, -px * c, px * (extent / 2 - offset[1]) - 0.5]])
        if self.bitmap is not None:
            return self._bitmap_ink(size_px, a)
        img = np.zeros((size_px, size_px), np.uint8)
        # cv2 draws thickness t as t + 1 (t even) or t + 2 (t odd) pixels
        thickness = max(1, int(round(STROKE_WIDTH * px - 1.5)))
        for stroke in self.strokes:
            pix = stroke @ a[:, :2].T + a[:, 2]
            pts = np.round(pix * 16).astype(np.int32).reshape(-1, 1, 2)   # 4 fractional bits
            cv2.polylines(img, [pts], False, 1, thickness, cv2.LINE_8, shift=4)
        return img.astype(bool)

    def _bitmap_ink(self, size_px, plane_to_px):
        h, w = self.bitmap.shape
        mpp = self.metres_per_px
        # bitmap pixel (col, row) -> plane (x, y): centred, y up
        b = np.array([[mpp, 0.0, -mpp * (w - 1) / 2], [0.0, -mpp, mpp * (h - 1) / 2], [0, 0, 1]])
        m = plane_to_px @ b
        warped = cv2.warpAffine(self.bitmap.astype(np.uint8) * 255, m, (size_px, size_px),
                                flags=cv2.INTER_LINEAR, borderValue=0)
        return warped >= 128

    def texture(self, size_px, extent=BOARD_SIZE, offset=(0.0, 0.0), rotation=0.0):
        """Gray uint8 board texture: white ground, black ink."""
        return np.where(self.ink(size_px, extent, offset, rotation), 0, 255).astype(np.uint8)


def superformula(phi, m, n1, n2, n3, a=1.0, b=1.0):
    """Gielis' superformula radius (paper eq 11), without rho."""
    t = m * np.asarray(phi, float) / 4
    return (np.abs(np.cos(t) / a) ** n2 + np.abs(np.sin(t) / b) ** n3) ** (-1.0 / n1)


def _rho(kind, phi, m):
    if kind in ('1', 1):
        return np.ones_like(phi)
    if kind == 'phi':
        return phi
    if kind == 'cos':
        return np.cos(m * phi)
    if kind.startswith('exp'):
        try:
            k = float(kind[3:])
        except ValueError:
            raise ValueError(f'rho expK needs a number K, got {kind!r}') from None
        if not abs(k) <= EXP_RHO_MAX:
            raise ValueError(f'rho expK needs |K| <= {EXP_RHO_MAX:g}, got {kind!r}')
        return np.exp(k * phi)
    raise ValueError(f'rho must be 1, phi, cos or expK, got {kind!r}')


def closing_turns(m, n2, n3, a, b, rho):
    """Turns after which a superformula curve with rho = 1 or cos(m phi) closes."""
    # the radius repeats every 2 pi / m (n2 = n3, a = b) or 4 pi / m in phi
    period = Fraction(m).limit_denominator(1000)
    period = (2 if (n2 == n3 and a == b) else 4) / period       # in units of pi
    turns = Fraction(1)
    while (2 * turns) % period != 0:       # swept angle 2 pi turns must be a period multiple
        turns += 1
        if turns > 50:
            raise ValueError(f'superformula with m={m} does not close within 50 turns')
    return int(turns)


def _fit(strokes, stretch_x=1.0):
    """Scale (and optionally stretch) centred polylines so the farthest point is FIT_RADIUS."""
    strokes = [np.asarray(s, float) * [stretch_x, 1.0] for s in strokes]
    r = max(np.max(np.hypot(s[:, 0], s[:, 1])) for s in strokes)
    return tuple(_densify(s * (FIT_RADIUS / r)) for s in strokes)


def _densify(pts, step=0.002):
    """Split segments longer than `step` m (sharp superformula tips sweep fast in phi)."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    pieces = np.maximum(1, np.ceil(seg / step).astype(int))
    if pieces.max() == 1 or len(pts) == 2:
        return pts
    out = [pts[:1]]
    for a, b, k in zip(pts[:-1], pts[1:], pieces):
        out.append(a + (b - a) * (np.arange(1, k + 1)[:, None] / k))
    return np.concatenate(out)


def superformula_pattern(name, m, n1, n2, n3, a=1.0, b=1.0, rho='1', turns=None,
                         learned=False, stretch_x=1.0):
    """A pattern traced by r(phi) = rho(phi) f(phi) over phi in [0, 2 pi turns]."""
    closes = rho in ('1', 'cos')
    if turns is None:
        turns = closing_turns(m, n2, n3, a, b, rho) if closes else {'phi': 3}.get(rho, 2)
    phi = np.linspace(0.0, 2 * np.pi * turns, int(SAMPLES_PER_TURN * turns) + 1)
    with np.errstate(all='ignore'):
        r = _rho(rho, phi, m) * superformula(phi, m, n1, n2, n3, a, b)
    if not np.all(np.isfinite(r)) or not np.max(np.abs(r)) > 0:
        raise ValueError(f'superformula {name!r}: the radius is not finite and positive everywhere')
    pts = np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)
    closed = closes and float(turns) == closing_turns(m, n2, n3, a, b, rho)
    if closed:
        pts[-1] = pts[0]            # exact closure (floating point leaves ~1e-16)
    return Pattern(name, _fit([pts], stretch_x), closed=closed, learned=learned,
                   turns=float(turns))


def _circle(r, n=SAMPLES_PER_TURN):
    t = np.linspace(0, 2 * np.pi, n + 1)
    pts = np.stack([r * np.cos(t), r * np.sin(t)], axis=-1)
    pts[-1] = pts[0]
    return pts


def _lemniscate(n=SAMPLES_PER_TURN):
    t = np.linspace(0, 2 * np.pi, n + 1)
    d = 1 + np.sin(t) ** 2
    pts = np.stack([np.cos(t) / d, np.sin(t) * np.cos(t) / d], axis=-1)
    pts[-1] = pts[0]
    return pts


def _build():
    sf = superformula_pattern
    learned = [
        Pattern('circle', _fit([_circle(1.0)]), learned=True),
        # two concentric circles, the inner at half the radius (1.5 dot diameters apart)
        Pattern('double_circle', _fit([_circle(1.0), _circle(0.5)]), learned=True),
        Pattern('lemniscate', _fit([_lemniscate()]), learned=True),
        sf('diamond', 4, 1, 1, 1, learned=True, stretch_x=1.5),
        sf('nuphar_luteum', 3, 4.5, 10, 10, learned=True),
        sf('scrophularia_nodosa', 4, 12, 15, 15, learned=True),
        sf('equisetum_stem', 7, 10, 6, 6, learned=True),
        sf('raspberry', 5, 4, 4, 4, learned=True),
        sf('starfish1', 5, 2, 7, 7, learned=True),
        sf('starfish2', 5, 2, 13, 13, learned=True),
        sf('spiral1', 4, 100, 100, 100, rho='exp0.2', turns=2, learned=True),
        sf('spiral2', 10, 5, 5, 5, rho='exp0.2', turns=2, learned=True),
        sf('archimedes_spiral', 6, 250, 100, 100, rho='phi', turns=3, learned=True),
        sf('modified_rose1', 2.5, 1 / 1.3, 2.7, 2.7, rho='cos', learned=True),
        sf('modified_rose2', 2.5, 5, 5, 5, rho='cos', learned=True),
    ]
    unlearned = [
        Pattern('line', _fit([np.array([[-1.0, 0.0], [1.0, 0.0]])]), closed=False),
        sf('eye', 2, 0.5, 0.5, 0.5),
        sf('concave_star', 5, 1, 1, 1),
        sf('bean', 2, 1, 4, 8),
        sf('spark', 6, 1, 4, 8),
    ]
    return {p.name: p for p in learned + unlearned}


PATTERNS = _build()
LEARNED = tuple(n for n, p in PATTERNS.items() if p.learned)       # paper Fig. 3 (a)-(o)
UNLEARNED = tuple(n for n, p in PATTERNS.items() if not p.learned)  # paper Fig. 11 (a)-(e)


def parse_superformula(spec):
    """'superformula:m=5,n1=2,n2=7,n3=7,rho=exp0.2,turns=2' -> Pattern."""
    body = spec.split(':', 1)[1]
    kv = {}
    for item in filter(None, body.split(',')):
        key, sep, value = item.partition('=')
        if not sep:
            raise ValueError(f'superformula item {item!r} is not key=value')
        kv[key.strip()] = value.strip()
    unknown = set(kv) - {'m', 'n1', 'n2', 'n3', 'a', 'b', 'rho', 'turns'}
    if unknown:
        raise ValueError(f'superformula: unknown keys {sorted(unknown)}')
    try:
        m, n1 = float(kv['m']), float(kv['n1'])
        n2 = float(kv.get('n2', kv['n1'] if 'n3' not in kv else kv['n3']))
        n3 = float(kv.get('n3', n2))
        a, b = float(kv.get('a', 1)), float(kv.get('b', 1))
        turns = float(kv['turns']) if 'turns' in kv else None
    except KeyError as e:
        raise ValueError(f'superformula spec needs {e.args[0]}=') from None
    except ValueError:
        raise ValueError(f'superformula values must be numbers: {spec!r}') from None
    values = dict(m=m, n1=n1, n2=n2, n3=n3, a=a, b=b, **({} if turns is None else {'turns': turns}))
    for key, value in values.items():
        lo, hi = SUPERFORMULA_BOUNDS[key]
        if not lo <= value <= hi:            # NaN fails too
            raise ValueError(f'superformula {key}={value:g} is outside [{lo:g}, {hi:g}]')
    if abs(n1) < 1e-3:
        raise ValueError('superformula needs n1 != 0')
    rho = kv.get('rho', '1')
    _rho(rho, np.zeros(1), m)              # validates rho
    try:
        pattern = superformula_pattern(spec, m, n1, n2, n3, a, b, rho, turns)
    except (OverflowError, ZeroDivisionError, FloatingPointError) as e:
        raise ValueError(f'superformula {spec!r} cannot be drawn: {e}') from None
    return pattern


def load_png(path):
    """A PNG of dark strokes on a light ground -> bitmap Pattern fitted to the circle.

    The strokes are redrawn at the built-in patterns' width, whatever width they came with:
    the ink is thinned to its centre line, fitted so that the farthest centre-line point is
    at FIT_RADIUS (as the built-ins' polylines are) and widened to STROKE_WIDTH. A 1 px pen
    drawing and a marker drawing of the same shape give the same pattern.
    """
    width, height = png_size(path)
    if width * height > MAX_PNG_PIXELS:
        raise ValueError(f'{path!r} is {width} x {height} px; at most {MAX_PNG_PIXELS // 2**20} Mpx, '
                         'scale it down first')
    gray = cv2.imread(os.fspath(path), cv2.IMREAD_GRAYSCALE)
    if gray is None:
        raise ValueError(f'cannot read image {path!r}')
    _, ink = cv2.threshold(gray, 0, 1, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
    if gray.max() - gray.min() < 32 or not ink.any():
        raise ValueError(f'{path!r}: no dark strokes on a light ground')
    work = _to_work_scale(ink)
    centre_line = skeletonize(work)
    rows, cols = np.nonzero(centre_line)
    cr, cc = (rows.min() + rows.max()) / 2, (cols.min() + cols.max()) / 2
    radius = float(np.max(np.hypot(rows - cr, cols - cc)))
    if radius < cv2.distanceTransform(work.astype(np.uint8), cv2.DIST_L2, 5).max():
        raise ValueError(f'{path!r}: the ink is a dot or a filled shape, not strokes '
                         '(draw its outline)')
    mpp = FIT_RADIUS / radius
    stroke_px = STROKE_WIDTH / mpp
    half = int(math.ceil(radius + stroke_px / 2)) + 2
    canvas = np.ones((2 * half + 1, 2 * half + 1), np.uint8)
    canvas[rows - int(cr) + half, cols - int(cc) + half] = 0   # int(): no two rows merge
    # every pixel whose centre is within half a stroke (less half a pixel) of the line
    off_line = cv2.distanceTransform(canvas, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return Pattern(os.fspath(path), bitmap=off_line <= stroke_px / 2 - 0.5, closed=False,
                   metres_per_px=mpp)


def _to_work_scale(ink):
    """The ink's bounding square resampled so the drawing's radius is WORK_RADIUS_PX.

    One working scale for any input size: the thinning costs the same for a 4 k and a 200 px
    drawing, and the redrawn stroke is about WORK_STROKE_PX wide whatever the input's scale.
    Shrinking keeps any covered pixel, so a 1 px line survives.
    """
    rows, cols = np.nonzero(ink)
    cr, cc = (rows.min() + rows.max()) / 2, (cols.min() + cols.max()) / 2
    radius = float(np.max(np.hypot(rows - cr, cols - cc))) + 0.5
    scale = WORK_RADIUS_PX / radius
    half = int(math.ceil(radius)) + 1
    box = np.zeros((2 * half + 1, 2 * half + 1), np.uint8)
    box[rows - int(cr) + half, cols - int(cc) + half] = 255
    size = max(3, int(round(box.shape[0] * scale)))
    if scale < 1:
        return cv2.resize(box, (size, size), interpolation=cv2.INTER_AREA) > 0
    return cv2.resize(box, (size, size), interpolation=cv2.INTER_LINEAR) >= 128


def skeletonize(mask, keep=0.75):
    """Bool 1 px centre line of a bool mask: Zhang-Suen thinning, then its spurs pruned.

    opencv-contrib's ximgproc.thinning is not in the pinned opencv-python-headless, nor is
    scikit-image in requirements.txt, so the thinning is Zhang and Suen's (CACM 27(3), 1984),
    each sub-iteration one cv2.filter2D (the 8 neighbours as one byte) and a table look-up.
    A ragged edge grows short branches: a centre-line point is kept only where the ink is at
    least `keep` times as wide as the widest around it (cv2.distanceTransform).
    """
    img = np.pad(mask.astype(np.uint8), 1)
    while True:
        removed = 0
        for table in _ZHANG_SUEN:
            code = cv2.filter2D(img, cv2.CV_16U, _NEIGHBOUR_BITS, borderType=cv2.BORDER_CONSTANT)
            delete = (img == 1) & table[code]
            img[delete] = 0
            removed += int(np.count_nonzero(delete))
        if not removed:
            break
    half_width = cv2.distanceTransform(np.pad(mask.astype(np.uint8), 1), cv2.DIST_L2, 5)
    half_width[img == 0] = 0
    reach = 2 * int(math.ceil(half_width.max())) + 3
    around = cv2.dilate(half_width, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (reach, reach)))
    return ((img == 1) & (half_width >= keep * around))[1:-1, 1:-1]


# The 8 neighbours P2..P9 (clockwise from north, Zhang and Suen's names) as bits 0..7.
_NEIGHBOUR_BITS = np.array([[128, 1, 2], [64, 0, 4], [32, 16, 8]], np.float32)


def _zhang_suen_tables():
    """Per sub-iteration: which of the 256 neighbourhoods make a pixel deletable."""
    tables = np.zeros((2, 256), bool)
    for code in range(256):
        p = [(code >> i) & 1 for i in range(8)]                    # P2..P9
        b = sum(p)
        a = sum(p[i] == 0 and p[(i + 1) % 8] == 1 for i in range(8))
        p2, p4, p6, p8 = p[0], p[2], p[4], p[6]
        if 2 <= b <= 6 and a == 1:
            tables[0, code] = p2 * p4 * p6 == 0 and p4 * p6 * p8 == 0
            tables[1, code] = p2 * p4 * p8 == 0 and p2 * p6 * p8 == 0
    return tables


_ZHANG_SUEN = _zhang_suen_tables()


def png_size(path):
    """(width, height) from a PNG's header, read before any pixel is (ValueError if not a PNG)."""
    try:
        with open(path, 'rb') as f:
            head = f.read(24)
    except OSError as e:
        raise ValueError(f'cannot read image {path!r}: {e.strerror}') from None
    if len(head) < 24 or head[:8] != b'\x89PNG\r\n\x1a\n' or head[12:16] != b'IHDR':
        raise ValueError(f'{path!r} is not a PNG file')
    return int.from_bytes(head[16:20], 'big'), int.from_bytes(head[20:24], 'big')


GROUPS = ('learned', 'unlearned', 'all')


def parse_list(text):
    """The one pattern-list syntax of every CLI: comma-separated items, each a pattern name,
    a group (learned, unlearned, all), a superformula spec or a PNG path. A superformula's
    own commas are kept: an item with '=' continues the spec before it, as in
    'circle,superformula:m=5,n1=2,n2=7,n3=7,spark'. -> list of specs, each checked
    (ValueError names the bad one)."""
    items = []
    for chunk in (c.strip() for c in str(text).split(',')):
        if not chunk:
            continue
        if '=' in chunk and not chunk.startswith('superformula:') and items \
                and items[-1].startswith('superformula:'):
            items[-1] += ',' + chunk
        else:
            items.append(chunk)
    groups = {'learned': list(LEARNED), 'unlearned': list(UNLEARNED),
              'all': list(LEARNED) + list(UNLEARNED)}
    specs = []
    for item in items:
        if item in groups:
            specs += groups[item]
        else:
            resolve(item)
            specs.append(item)
    if not specs:
        raise ValueError(f'no pattern given in {text!r}: name at least one (or learned, unlearned, all)')
    return specs


def resolve(spec):
    """A pattern name, a superformula spec or a PNG path -> Pattern (ValueError otherwise)."""
    if isinstance(spec, Pattern):
        return spec
    if spec in PATTERNS:
        return PATTERNS[spec]
    if spec.startswith('superformula:'):
        return parse_superformula(spec)
    if spec.lower().endswith('.png') and os.path.isfile(spec):
        return load_png(spec)
    raise ValueError(f'unknown pattern {spec!r}; valid: {", ".join(PATTERNS)}, '
                     'superformula:m=..,n1=..,n2=..,n3=.. or a path to a .png')
