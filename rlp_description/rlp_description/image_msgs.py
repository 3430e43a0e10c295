"""sensor_msgs/Image <-> numpy RGB, with the checks a node needs to survive bad input."""
import array

import cv2
import numpy as np
from sensor_msgs.msg import Image

CHANNELS = {'rgb8': 3, 'bgr8': 3, 'rgba8': 4}
IMAGE_SIZE = 96      # the graph's images, camera to policy, are 96 x 96 (docs/design.md section 2)


class BadImage(ValueError):
    """An image that cannot be decoded; `reason` is a short key for rate-limited logs."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


def decode(msg):
    """The image of an rgb8, bgr8 or rgba8 message as an H x W x 3 RGB uint8 array."""
    encoding = msg.encoding
    if encoding not in CHANNELS:
        raise BadImage('encoding', f'unsupported encoding {encoding!r} '
                                   f'(expected one of {", ".join(CHANNELS)})')
    channels = CHANNELS[encoding]
    height, width, step = msg.height, msg.width, msg.step
    if height == 0 or width == 0:
        raise BadImage('size', f'zero size ({width} x {height})')
    if step < width * channels:
        raise BadImage('step', f'step {step} is smaller than width x channels '
                               f'({width} x {channels} = {width * channels})')
    data = msg.data
    if len(data) < step * height:
        raise BadImage('data', f'data of {len(data)} bytes is shorter than step x height '
                               f'({step} x {height} = {step * height})')
    buffer = np.frombuffer(data, np.uint8, count=step * height) if _is_buffer(data) \
        else np.asarray(data[:step * height], np.uint8)
    pixels = buffer.reshape(height, step)[:, :width * channels].reshape(height, width, channels)
    if encoding == 'bgr8':
        return cv2.cvtColor(pixels, cv2.COLOR_BGR2RGB)
    if encoding == 'rgba8':
        return cv2.cvtColor(pixels, cv2.COLOR_RGBA2RGB)
    return np.ascontiguousarray(pixels)


def resize(rgb, width, height):
    """rgb resized to width x height (area averaging when shrinking), or rgb itself."""
    h, w = rgb.shape[:2]
    if (w, h) == (width, height):
        return rgb
    shrink = w >= width and h >= height
    return cv2.resize(rgb, (width, height),
                      interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def encode(rgb, header):
    """An rgb8 Image message of an H x W x 3 uint8 array, with the given header."""
    msg = Image()
    msg.header = header
    msg.height, msg.width = int(rgb.shape[0]), int(rgb.shape[1])
    msg.encoding = 'rgb8'
    msg.is_bigendian = 0
    msg.step = 3 * msg.width
    # array('B') is what rclpy stores; handing it over skips rclpy's per-element check.
    msg.data = array.array('B', np.ascontiguousarray(rgb, np.uint8).tobytes())
    return msg


def _is_buffer(data):
    return isinstance(data, (bytes, bytearray, memoryview, array.array, np.ndarray))
