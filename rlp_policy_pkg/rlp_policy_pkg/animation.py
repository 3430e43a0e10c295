"""An episode as an animated GIF: the camera image with the beam's path growing, and I_reduce.

    write_gif('out/ep01_circle.gif', camera, reduced, pixels)

Each frame puts the camera image (/camera/image_raw) with the laser's path so far drawn over
it beside the reduced pattern I_reduce (/prr/image) of the same stamp, both upscaled with
nearest neighbour so that the 96 px images stay sharp.
"""
import math

import cv2
import imageio.v3 as iio
import numpy as np

PATH_RGB = (0, 200, 255)        # the path, cyan: apart from the red dot and the black ink
GAP_PX = 4                      # white between the two panels


def frames(camera, reduced, pixels, every=2, scale=3):
    """[H x W' x 3 uint8] for every `every`-th I_reduce frame.

    camera, reduced: [(stamp ns, H x W x 3 uint8)] in time order; pixels: {stamp ns: (x, y,
    area)} (x, y in image pixels, NaN when the dot was not seen). A reduced frame whose
    camera frame is missing shows the latest camera frame before it.
    """
    cam = sorted(camera, key=lambda f: f[0])
    path, out, c = [], [], -1
    for k, (stamp, prr) in enumerate(reduced):
        x, y, _ = pixels.get(stamp, (math.nan, math.nan, 0.0))
        if math.isfinite(x) and math.isfinite(y):
            path.append(((x + 0.5) * scale - 0.5, (y + 0.5) * scale - 0.5))
        while c + 1 < len(cam) and cam[c + 1][0] <= stamp:
            c += 1
        if k % every:
            continue
        left = _upscale(cam[c][1] if c >= 0 else np.zeros_like(prr), scale)
        if len(path) > 1:
            pts = np.round(np.array(path) * 16).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(left, [pts], False, PATH_RGB, 1, cv2.LINE_8, shift=4)
        right = _upscale(prr, scale)
        gap = np.full((left.shape[0], GAP_PX, 3), 255, np.uint8)
        out.append(np.concatenate([left, gap, right], axis=1))
    return out


def _upscale(image, scale):
    return np.ascontiguousarray(np.repeat(np.repeat(image, scale, axis=0), scale, axis=1))


def write_gif(path, camera, reduced, pixels, every=2, scale=3, frame_s=0.1):
    """Write the episode's frames (see frames()) to `path` as a looping GIF; returns path."""
    images = frames(camera, reduced, pixels, every, scale)
    if not images:
        raise ValueError('no frames to animate')
    iio.imwrite(path, np.stack(images), extension='.gif', duration=int(frame_s * 1000), loop=0)
    return path
