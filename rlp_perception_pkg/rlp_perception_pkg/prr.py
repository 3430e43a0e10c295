"""Pattern reduction and repaint (PRR), Algorithm 1 of the paper, with OpenCV.

Images are RGB uint8. Batches are N x H x W x 3 (NHWC, as cameras and OpenCV give them;
a policy wanting N x 3 x H x W transposes). Masks are uint8 with values 0 and 255 (the
OpenCV convention), shape N x H x W.

Algorithm 1 applied sequentially, with the memory image I_t^reduce standing in for I_t:

  lines 1-4  plane mask: gray -> Gaussian blur -> threshold -> morphology
  lines 5-7  laser mask: HSV -> colour slicing for saturated red -> AND plane mask
  line 8     reduction: memory pixels under the laser at t take the board colour
  lines 9-10 repaint: the laser pixels of frame t+1 are copied onto the memory,
             giving I_{t+1}^reduce

The memory's background is frozen at the episode's first frame and reductions only
paint board colour onto the board, so the memory's plane mask is that of the first frame:
it is computed once per episode, at reset, and each step costs only lines 5-10 (line 9
of Algorithm 1 likewise repeats lines 5-7 only, reusing B_t^plane).

The pattern is the dark pixels of the first frame inside the plane mask. It is tracked
as a mask (the red dot is dark in gray too, so re-thresholding the memory would count
it): every laser mask is removed from it, which is exactly what reduction does to the
memory's dark pixels.
"""
from dataclasses import dataclass

import cv2
import numpy as np

# OpenCV hue runs 0..179. Read as BGR, an RGB red becomes blue (hue 120), away from the
# 0/180 wrap, so one inRange call slices it.
_RED_AS_BLUE_HUE = 120


@dataclass(frozen=True)
class PRRParams:
    """Thresholds and kernel sizes. The defaults suit 96 x 96 frames of a white board
    (gray 255 from both of the simulator's renderers; down to about 200 still works),
    black 2 cm strokes and a saturated red dot, on a background that is darker than the
    board or colourful (the simulator's is at most 150 in every channel)."""

    blur_ksize: int = 3            # Gaussian kernel of line 2 (odd), sigma from the size
    plane_gray_min: int = 180      # line 3: the blurred gray of board pixels is >= this
    plane_sat_max: int = 60        # line 3: and their HSV saturation (0..255) <= this:
    #                                a bright yellow background is bright but not white
    close_ksize: int = 5           # line 4: elliptic closing bridges strokes and the dot
    open_ksize: int = 3            # line 4: elliptic opening drops bright specks
    min_plane_px: int = 100        # smaller than this largest component: no board seen
    laser_hue_halfwidth: int = 12  # line 6: |hue - red| <= this (OpenCV hue, 0..179)
    laser_sat_min: int = 80        # line 6: HSV saturation >= this (0..255); above
    #                                plane_sat_max, so no board pixel is laser
    laser_val_min: int = 60        # line 6: HSV value >= this (0..255): the dot over a
    #                                stroke is darker red but still the dot
    pattern_val_max: int = 100     # pattern pixels: HSV value (max of R, G, B) <= this

    def __post_init__(self):
        for name in ('blur_ksize', 'close_ksize', 'open_ksize'):
            size = getattr(self, name)
            if not (isinstance(size, int) and size >= 1 and size % 2 == 1):
                raise ValueError(f'{name} must be an odd positive integer, got {size!r}')
        for name in ('plane_gray_min', 'plane_sat_max', 'laser_sat_min', 'laser_val_min',
                     'pattern_val_max'):
            if not 0 <= getattr(self, name) <= 255:
                raise ValueError(f'{name} must be within 0..255, got {getattr(self, name)!r}')
        if not 0 <= self.laser_hue_halfwidth < 90:
            raise ValueError(f'laser_hue_halfwidth must be within 0..89, '
                             f'got {self.laser_hue_halfwidth!r}')


def plane_mask(frame, params=PRRParams()):
    """Lines 1-4 for one H x W x 3 frame: the board as a filled uint8 mask.

    The thresholded image is closed (strokes and the dot are holes in it), opened, cut
    down to its largest connected component (bright background blobs are not the
    board) and its holes are filled (whatever lies on the board is on the plane).
    """
    gray = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
    blur = cv2.GaussianBlur(gray, (params.blur_ksize, params.blur_ksize), 0)
    saturation = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)[..., 1]
    binary = cv2.bitwise_and(
        cv2.inRange(blur, params.plane_gray_min, 255),
        cv2.inRange(saturation, 0, params.plane_sat_max))
    # Zeros around the image: OpenCV's default border would count the outside as board
    # when eroding, and close the gap between a board and a near image edge.
    pad = max(params.close_ksize, params.open_ksize)
    binary = cv2.copyMakeBorder(binary, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=0)
    binary = cv2.morphologyEx(binary, cv2.MORPH_CLOSE, _ellipse(params.close_ksize))
    binary = cv2.morphologyEx(binary, cv2.MORPH_OPEN, _ellipse(params.open_ksize))
    binary = binary[pad:-pad, pad:-pad]
    count, labels, stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=4)
    plane = np.zeros_like(binary)
    if count < 2:
        return plane
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[largest, cv2.CC_STAT_AREA] < params.min_plane_px:
        return plane
    plane[labels == largest] = 255
    return _fill_holes(plane)


def laser_mask(frames, plane, params=PRRParams()):
    """Lines 5-7 for a frame H x W x 3 (or a stack (N*H) x W x 3) and its plane mask."""
    hsv = cv2.cvtColor(frames, cv2.COLOR_BGR2HSV)  # BGR on purpose: red -> hue 120
    hw = params.laser_hue_halfwidth
    red = cv2.inRange(hsv, (_RED_AS_BLUE_HUE - hw, params.laser_sat_min, params.laser_val_min),
                      (_RED_AS_BLUE_HUE + hw, 255, 255))
    return cv2.bitwise_and(red, plane)


def pattern_mask(frame, plane, params=PRRParams()):
    """The dark pixels of a frame inside its plane mask (uint8 mask)."""
    value = frame.max(axis=-1)
    return cv2.bitwise_and(cv2.inRange(value, 0, params.pattern_val_max), plane)


def board_colour(frame, plane, params=PRRParams()):
    """The board's colour: the median of the plane's bright (HSV value), unsaturated
    pixels; white if there are none."""
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
    white = cv2.bitwise_and(plane, cv2.bitwise_and(
        cv2.inRange(hsv[..., 2], params.plane_gray_min, 255),
        cv2.inRange(hsv[..., 1], 0, params.plane_sat_max)))
    pixels = frame[white > 0]
    if len(pixels) == 0:
        return np.array([255, 255, 255], np.uint8)
    return np.median(pixels, axis=0).astype(np.uint8)


@dataclass
class PRRBatchResult:
    """One step of N environments. Later steps and resets leave these arrays alone."""

    image: np.ndarray         # N x H x W x 3 uint8: I_{t+1}^reduce
    laser: np.ndarray         # N x H x W uint8 {0, 255}: B_{t+1}^laser (on the plane)
    laser_px: np.ndarray      # N int: sum of B_{t+1}^laser
    overlap_px: np.ndarray    # N int: sum of B_t^pattern AND B_{t+1}^laser
    centroid: np.ndarray      # N x 2 float: laser centroid (x, y) in pixels, NaN if none
    remaining_px: np.ndarray  # N int: pattern pixels left after this step
    pattern_px: np.ndarray    # N int: pattern pixels at the episode's start


class BatchPRR:
    """PRR for N environments at once; each environment is reset on its own.

    reset(frames, env_ids) starts episodes (the frame is the initial pattern); step(frames)
    advances all N. Per step the work is a handful of OpenCV calls over the N frames
    stacked into one (N*H) x W image, so the cost per frame falls with N. The state
    arrays below (memory, plane, pattern, laser) are N x H x W (x 3) views of it.
    """

    def __init__(self, num_envs, height=96, width=96, params=PRRParams()):
        self.num_envs, self.height, self.width = num_envs, height, width
        self.params = params
        rows = num_envs * height
        # Stacked 2-D state: OpenCV calls see one tall image.
        self._memory = np.zeros((rows, width, 3), np.uint8)   # I^reduce
        self._board = np.zeros((rows, width, 3), np.uint8)    # board colour, filled
        self._plane = np.zeros((rows, width), np.uint8)       # B^plane of the first frame
        self._pattern = np.zeros((rows, width), np.uint8)     # B^pattern not yet reduced
        self._laser = np.zeros((rows, width), np.uint8)       # B^laser of the last frame
        self.pattern_px = np.zeros(num_envs, np.int64)
        self.remaining_px = np.zeros(num_envs, np.int64)
        self.centroid = np.full((num_envs, 2), np.nan)        # of the last laser mask
        self.board_colour = np.zeros((num_envs, 3), np.uint8)  # what reduction paints
        self._started = np.zeros(num_envs, bool)

    memory = property(lambda self: self._frames(self._memory))
    plane = property(lambda self: self._frames(self._plane))
    pattern = property(lambda self: self._frames(self._pattern))
    laser = property(lambda self: self._frames(self._laser))

    def reset(self, frames, env_ids=None):
        """Start episodes: frames (k x H x W x 3) are the initial images of envs env_ids
        (all envs if None). Returns their I^reduce (the frames themselves)."""
        ids = np.arange(self.num_envs) if env_ids is None else np.atleast_1d(env_ids)
        frames = self._check(frames, len(ids))
        p = self.params
        self._laser = self._laser.copy()  # the last result's laser stays as it was
        for i, frame in zip(ids, frames):
            plane = plane_mask(frame, p)
            laser = laser_mask(frame, plane, p)
            pattern = cv2.subtract(pattern_mask(frame, plane, p), laser)
            self.memory[i], self.plane[i], self.laser[i], self.pattern[i] = (
                frame, plane, laser, pattern)
            self.board_colour[i] = board_colour(frame, plane, p)
            self._frames(self._board)[i] = self.board_colour[i]
            self.pattern_px[i] = self.remaining_px[i] = cv2.countNonZero(pattern)
            self.centroid[i] = _per_frame_centroids(laser, 1, self.height)[1][0]
            self._started[i] = True
        return self.memory[ids].copy()

    def step(self, frames):
        """One PRR step of all envs with their next frames (N x H x W x 3)."""
        if not self._started.all():
            raise RuntimeError('reset() every environment before step()')
        frames = self._check(frames, self.num_envs).reshape(self._memory.shape)
        laser = laser_mask(frames, self._plane, self.params)
        # Line 8: reduce under the laser at t. Line 10: repaint the laser at t+1.
        cv2.copyTo(self._board, self._laser, self._memory)
        cv2.copyTo(frames, laser, self._memory)
        hits = cv2.bitwise_and(self._pattern, laser)
        cv2.subtract(self._pattern, laser, dst=self._pattern)
        self._laser = laser
        laser_px, centroid = _per_frame_centroids(laser, self.num_envs, self.height)
        overlap_px = _per_frame_counts(hits, self.num_envs)
        self.remaining_px -= overlap_px
        self.centroid = centroid
        return PRRBatchResult(self.memory.copy(), self.laser, laser_px, overlap_px, centroid,
                              self.remaining_px.copy(), self.pattern_px.copy())

    def _frames(self, stacked):
        return stacked.reshape(self.num_envs, self.height, *stacked.shape[1:])

    def _check(self, frames, count):
        frames = np.asarray(frames)
        expected = (count, self.height, self.width, 3)
        if frames.shape != expected or frames.dtype != np.uint8:
            raise ValueError(f'frames must be uint8 {expected}, got {frames.dtype} {frames.shape}')
        return np.ascontiguousarray(frames)


@dataclass
class PRRResult:
    """One step of one environment; see PRRBatchResult."""

    image: np.ndarray   # H x W x 3 uint8
    laser: np.ndarray   # H x W uint8 {0, 255}
    laser_px: int
    overlap_px: int
    centroid: tuple     # (x, y) pixels, NaN if the laser is not on the plane
    remaining_px: int
    pattern_px: int

    @property
    def laser_on_plane(self):
        return self.laser_px > 0


class PRR:
    """Single-frame PRR: BatchPRR with one environment, so results are identical."""

    def __init__(self, height=96, width=96, params=PRRParams()):
        self._batch = BatchPRR(1, height, width, params)

    @property
    def params(self):
        return self._batch.params

    @property
    def plane(self):
        return self._batch.plane[0]

    @property
    def pattern(self):
        """The pattern pixels not reduced yet (uint8 mask)."""
        return self._batch.pattern[0]

    @property
    def laser(self):
        """The last frame's laser mask (uint8)."""
        return self._batch.laser[0]

    @property
    def centroid(self):
        """The last frame's laser centroid (x, y), NaN if none."""
        return tuple(float(c) for c in self._batch.centroid[0])

    @property
    def board_colour(self):
        """The RGB colour reduction paints, estimated from the first frame."""
        return self._batch.board_colour[0]

    @property
    def pattern_px(self):
        return int(self._batch.pattern_px[0])

    @property
    def remaining_px(self):
        return int(self._batch.remaining_px[0])

    def reset(self, first_frame):
        """Start an episode; first_frame (H x W x 3) is the initial pattern image."""
        return self._batch.reset(np.asarray(first_frame)[None])[0]

    def step(self, frame):
        r = self._batch.step(np.asarray(frame)[None])
        return PRRResult(r.image[0], r.laser[0], int(r.laser_px[0]), int(r.overlap_px[0]),
                         (float(r.centroid[0, 0]), float(r.centroid[0, 1])),
                         int(r.remaining_px[0]), int(r.pattern_px[0]))


def _per_frame_counts(mask, n):
    """Nonzero pixels of each of the n frames of a stacked (n*H) x W mask."""
    if n == 1:
        return np.array([cv2.countNonZero(mask)])
    sums = cv2.reduce(mask.reshape(n, -1), 1, cv2.REDUCE_SUM, dtype=cv2.CV_32S)
    return sums.ravel().astype(np.int64) // 255


def _per_frame_centroids(mask, n, h):
    """Pixel count and centroid (x, y; NaN if empty) of each frame of a stacked mask.
    Laser masks are small, so working on the list of their pixels is cheap."""
    points = cv2.findNonZero(mask)
    count = np.zeros(n, np.int64)
    centroid = np.full((n, 2), np.nan)
    if points is None:
        return count, centroid
    points = points.reshape(-1, 2)
    if n == 1:
        count[0] = len(points)
        centroid[0] = points.mean(axis=0)
        return count, centroid
    frame = points[:, 1] // h
    count += np.bincount(frame, minlength=n)
    seen = count > 0
    local = points - np.stack([np.zeros_like(frame), frame * h], 1)
    for axis in (0, 1):
        sums = np.bincount(frame, weights=local[:, axis], minlength=n)
        centroid[seen, axis] = sums[seen] / count[seen]
    return count, centroid


def _ellipse(size):
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))


def _fill_holes(mask):
    """Fill the holes of a uint8 mask: what the border cannot reach without crossing it."""
    h, w = mask.shape
    outside = np.zeros((h + 2, w + 2), np.uint8)
    outside[1:-1, 1:-1] = mask
    cv2.floodFill(outside, None, (0, 0), 255)
    holes = cv2.bitwise_not(outside[1:-1, 1:-1])
    return cv2.bitwise_or(mask, holes)
