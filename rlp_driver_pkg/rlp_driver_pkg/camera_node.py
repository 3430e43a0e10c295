"""camera_node: frames from a real camera (or a video/image-sequence file) as /camera/image_raw.

`device` is a camera index (0), a device path (/dev/video0), a video file, or an image
sequence in OpenCV's printf form (frames/%04d.png). Frames are resized to width x height
and published as rgb8 at rate_hz with sensor-data QoS, stamped with the capture time (taken
as the frame is read, before any conversion): perception_node compares it with the
/rlp/episode stamp to tell frames of a new episode from older ones. A camera that vanishes is reopened
every reopen_s; a file that ends is replayed when `loop` is true, else the node idles.
"""
import sys

import cv2
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from rlp_description import topics as T
from rlp_description.image_msgs import IMAGE_SIZE, encode
from rlp_description.node_main import run
from rlp_description.qos import SENSOR_QOS


def open_capture(device):
    """cv2.VideoCapture for an index, a device path or a file; None when it does not open."""
    source = int(device) if str(device).strip().lstrip('-').isdigit() else str(device)
    cap = cv2.VideoCapture(source)
    if not cap.isOpened():
        cap.release()
        return None
    return cap


def is_live(device):
    text = str(device).strip()
    return text.isdigit() or text.startswith('/dev/')


class CameraNode(Node):

    def __init__(self, **kwargs):
        super().__init__('camera_node', **kwargs)
        # The device may come as an int (-p device:=0) or a string (-p device:=/dev/video0).
        self.device = self.declare_parameter('device', '0', ParameterDescriptor(dynamic_typing=True)).value
        self.width = self.declare_parameter('width', IMAGE_SIZE).value
        self.height = self.declare_parameter('height', IMAGE_SIZE).value
        rate_hz = self.declare_parameter('rate_hz', 20.0).value
        self.frame_id = self.declare_parameter('frame_id', T.CAMERA_FRAME).value
        self.loop = self.declare_parameter('loop', False).value
        self.reopen_s = self.declare_parameter('reopen_s', 1.0).value
        if self.width <= 0 or self.height <= 0 or rate_hz <= 0:
            raise ValueError(f'width, height and rate_hz must be positive '
                             f'(got {self.width}, {self.height}, {rate_hz})')

        self.pub = self.create_publisher(Image, T.CAMERA_IMAGE, SENSOR_QOS)
        self.cap = None
        self.finished = False
        self.frames = 0
        self.open_attempts = 0
        self.next_open_ns = 0
        self.create_timer(1.0 / rate_hz, self.tick)
        self.get_logger().info(f'camera {self.device!r} -> /camera/image_raw, '
                               f'{self.width}x{self.height} rgb8 at {rate_hz:g} Hz')

    def tick(self):
        if self.finished:
            return
        if self.cap is None and not self._open():
            return
        ok, frame = self.cap.read()
        stamp = self.get_clock().now().to_msg()       # capture time
        if not ok or frame is None:
            self._lost()
            return
        self._publish(frame, stamp)

    def _open(self):
        now = self.get_clock().now().nanoseconds
        if now < self.next_open_ns:
            return False
        self.open_attempts += 1
        self.cap = open_capture(self.device)
        if self.cap is None:
            self.next_open_ns = now + int(self.reopen_s * 1e9)
            self.get_logger().warning(f'cannot open camera {self.device!r}; retrying every {self.reopen_s:g} s',
                                      throttle_duration_sec=10.0)
            return False
        self.get_logger().info(f'camera {self.device!r} open')
        return True

    def _lost(self):
        self.cap.release()
        self.cap = None
        if is_live(self.device):
            self.get_logger().warning(f'camera {self.device!r} stopped delivering frames; reopening')
            self.next_open_ns = self.get_clock().now().nanoseconds + int(self.reopen_s * 1e9)
        elif not self.loop:
            self.finished = True
            self.get_logger().info(f'end of {self.device} after {self.frames} frames')
        # A looping file reopens on the next tick.

    def _publish(self, frame, stamp):
        if frame.ndim == 2:
            frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
        if frame.shape[1] != self.width or frame.shape[0] != self.height:
            frame = cv2.resize(frame, (self.width, self.height), interpolation=cv2.INTER_AREA)
        rgb = cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
        self.pub.publish(encode(rgb, Header(stamp=stamp, frame_id=self.frame_id)))
        self.frames += 1

    def destroy_node(self):
        if self.cap is not None:
            self.cap.release()
        super().destroy_node()


def main(args=None):
    return run(CameraNode, args, error_prefix='camera_node: ')


if __name__ == '__main__':
    sys.exit(main())
