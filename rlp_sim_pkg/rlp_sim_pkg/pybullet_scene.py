"""The scene's static bodies in a pybullet client: board, background, dot; and its camera.

The board and background are textured quads (explicit UVs, so texture pixel (col, row) lands
where textures.texture_to_plane says). Lighting is flat (ambient 1, no diffuse, specular or
shadow) so both renderers show the textures' own colours.

TinyRenderer takes one sample per pixel, so 2 px strokes come out jagged; a camera pixel
integrates the light over its area. camera_image(supersample=k) renders k x k samples per
pixel and area-averages them, as the fast renderer does for its static picture.
"""
import dataclasses
import os
import tempfile

import cv2
import numpy as np
import pybullet as p

from .geometry import matrix_to_quaternion
from .patterns import BOARD_SIZE
from .scene import BACKGROUND_CENTRE, BACKGROUND_SIZE, BOARD_AXES, DOT_RADIUS

HIDDEN = [0.0, 0.0, -50.0]          # where the dot waits while it is not shown
DOT_LIFT = 0.0015                   # m in front of the board, clear of depth fighting


def _quad(client, size):
    h = size / 2
    return p.createVisualShape(
        p.GEOM_MESH, vertices=[[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]],
        indices=[0, 2, 1, 0, 3, 2], uvs=[[0, 1], [1, 1], [1, 0], [0, 0]],
        normals=[[0, 0, 1]] * 4, physicsClientId=client)


def _texture(client, rgb):
    # loadTexture reads files only; TinyRenderer ignores changeTexture, and textures are
    # freed only by resetSimulation, so World rebuilds the bodies at every reset
    fd, path = tempfile.mkstemp(suffix='.png')
    os.close(fd)
    try:
        cv2.imwrite(path, rgb[..., ::-1])
        return p.loadTexture(path, physicsClientId=client)
    finally:
        os.unlink(path)


class PybulletScene:
    """Board, background and dot bodies of one scene, built in a fresh (reset) client."""

    def __init__(self, client, scene, board_rgb, background_rgb):
        self.client = client
        self._rotation = scene.board_rotation
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[BOARD_SIZE / 2, BOARD_SIZE / 2,
                                                              1e-4], physicsClientId=client)
        self.board = p.createMultiBody(0, col, _quad(client, BOARD_SIZE),
                                       scene.board_position.tolist(),
                                       matrix_to_quaternion(self._rotation).tolist(),
                                       physicsClientId=client)
        self.background = p.createMultiBody(0, -1, _quad(client, BACKGROUND_SIZE),
                                            BACKGROUND_CENTRE.tolist(),
                                            matrix_to_quaternion(BOARD_AXES).tolist(),
                                            physicsClientId=client)
        for body, rgb in ((self.board, board_rgb), (self.background, background_rgb)):
            p.changeVisualShape(body, -1, textureUniqueId=_texture(client, rgb),
                                rgbaColor=[1, 1, 1, 1], physicsClientId=client)
        dot = p.createVisualShape(p.GEOM_CYLINDER, radius=DOT_RADIUS, length=2e-4,
                                  rgbaColor=[1, 0, 0, 1], physicsClientId=client)
        self.dot = p.createMultiBody(0, -1, dot, HIDDEN, physicsClientId=client)

    def show_dot(self, world_point):
        """Put the dot at a world point on the board, or hide it (None)."""
        if world_point is None:
            pos, quat = HIDDEN, [0, 0, 0, 1]
        else:
            pos = (np.asarray(world_point) + DOT_LIFT * self._rotation[:, 2]).tolist()
            quat = matrix_to_quaternion(self._rotation).tolist()
        p.resetBasePositionAndOrientation(self.dot, pos, quat, physicsClientId=self.client)

    def ray(self, origin, direction, length=5.0):
        """World hit point of a ray on the board, or None."""
        end = np.asarray(origin) + length * np.asarray(direction)
        hit = p.rayTest(list(origin), end.tolist(), physicsClientId=self.client)[0]
        return np.array(hit[3]) if hit[0] == self.board else None


def supersampled_projection(scene, k):
    """Projection of a k-times larger image whose k x k blocks average to scene's pixels.

    TinyRenderer puts the principal point at (W/2, H/2 - 1) (see scene.intrinsics). Rendered
    k times larger it lands at (kW/2, kH/2 - 1) big pixels, which is not k times the small
    one: shift it by (k - 1)/2 big pixels right and up, an off-axis term in NDC.
    """
    big = dataclasses.replace(scene, width=scene.width * k, height=scene.height * k)
    proj = big.projection_matrix()
    proj[0, 2] = -(k - 1) / big.width
    proj[1, 2] = -(k - 1) / big.height
    return proj


def camera_image(client, scene, segmentation=False, supersample=1):
    """pybullet TinyRenderer image (H, W, 3) uint8 RGB, and the segmentation mask if asked.

    supersample=k: k x k samples per pixel, area-averaged (no segmentation then).
    """
    k = int(supersample)
    if k < 1 or (k > 1 and segmentation):
        raise ValueError(f'supersample must be >= 1, and 1 with segmentation; got {k}')
    w, h = scene.width * k, scene.height * k
    proj = scene.projection_matrix() if k == 1 else supersampled_projection(scene, k)
    _, _, rgba, _, seg = p.getCameraImage(
        w, h, scene.view_matrix().T.ravel().tolist(), proj.T.ravel().tolist(),
        renderer=p.ER_TINY_RENDERER,
        lightAmbientCoeff=1.0, lightDiffuseCoeff=0.0, lightSpecularCoeff=0.0, shadow=0,
        flags=0 if segmentation else p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    img = np.reshape(np.asarray(rgba, np.uint8), (h, w, 4))[..., :3]
    if k > 1:
        return cv2.resize(img, (scene.width, scene.height), interpolation=cv2.INTER_AREA)
    if segmentation:
        return img.copy(), np.reshape(np.asarray(seg), (h, w))
    return img.copy()
