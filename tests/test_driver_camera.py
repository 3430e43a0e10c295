"""camera_node in-process: a generated video file comes out as /camera/image_raw, in order."""
import pathlib
import sys

import cv2
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from rclpy_helpers import spin_until

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_driver_pkg'))

from rlp_driver_pkg.camera_node import CameraNode  # noqa: E402

FRAMES = 20


def frame_value(i):
    return 20 + 10 * i       # each frame a flat grey, brighter than the one before


def write_video(path, size=(64, 48)):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), 20.0, size)
    assert writer.isOpened(), 'OpenCV cannot write MJPG here'
    for i in range(FRAMES):
        frame = np.full((size[1], size[0], 3), frame_value(i), np.uint8)
        frame[:, :, 2] = 200           # red channel fixed: checks the BGR -> RGB swap
        writer.write(frame)
    writer.release()


def start(context, executor, device, **params):
    overrides = [Parameter('device', value=str(device)), Parameter('rate_hz', value=100.0),
                 Parameter('width', value=32), Parameter('height', value=24),
                 Parameter('reopen_s', value=0.05)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    camera = CameraNode(context=context, parameter_overrides=overrides)
    probe = Node('probe', context=context)
    images = []
    probe.create_subscription(Image, '/camera/image_raw', images.append, qos_profile_sensor_data)
    executor.add_node(probe)
    # Publish only once the probe is matched, so no frame is lost to discovery.
    spin_until(executor, lambda: probe.count_publishers('/camera/image_raw') > 0, timeout=10.0)
    executor.add_node(camera)
    return camera, images


def test_video_file_frames_in_order(context, executor, tmp_path):
    video = tmp_path / 'pattern.avi'
    write_video(video)
    camera, images = start(context, executor, video)
    spin_until(executor, lambda: camera.finished and len(images) >= FRAMES, timeout=10.0)
    assert len(images) == FRAMES                             # finished: no frame after them
    first = images[0]
    assert (first.encoding, first.width, first.height, first.step) == ('rgb8', 32, 24, 32 * 3)
    assert first.header.frame_id == 'camera'
    pixels = [np.frombuffer(bytes(m.data), np.uint8).reshape(24, 32, 3) for m in images]
    greens = [float(p[:, :, 1].mean()) for p in pixels]
    assert greens == pytest.approx([frame_value(i) for i in range(FRAMES)], abs=4)   # MJPG is lossy
    assert all(abs(float(p[:, :, 0].mean()) - 200) < 4 for p in pixels)              # red is red


def test_loop_replays_the_file(context, executor, tmp_path):
    video = tmp_path / 'pattern.avi'
    write_video(video)
    camera, images = start(context, executor, video, loop=True)
    spin_until(executor, lambda: len(images) >= FRAMES + 5, timeout=10.0)
    greens = [int(np.frombuffer(bytes(m.data), np.uint8)[1]) for m in images[FRAMES:FRAMES + 3]]
    assert greens == pytest.approx([frame_value(i) for i in range(3)], abs=4)
    assert not camera.finished


def test_missing_camera_is_retried_until_it_appears(context, executor, tmp_path):
    video = tmp_path / 'later.avi'
    camera, images = start(context, executor, video)
    spin_until(executor, lambda: camera.open_attempts >= 2, timeout=10.0)    # retried, in vain
    assert images == [] and camera.cap is None and not camera.finished
    write_video(video)                                       # the camera comes (back)
    spin_until(executor, lambda: len(images) >= 5, timeout=10.0)


def test_bad_size_is_a_clear_error(context):
    with pytest.raises(ValueError, match='must be positive'):
        CameraNode(context=context, parameter_overrides=[Parameter('width', value=0)])
