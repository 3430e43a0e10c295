"""The two textures of a scene, shared by both renderers: the board and the background."""
import numpy as np

from . import patterns as P
from .perlin import background_texture

BOARD_TEXTURE_PX = 256          # 2 mm texels; a 2 cm stroke is 10 texels wide
BACKGROUND_TEXTURE_PX = 128     # 2.3 cm texels over the 3 m background (it is only noise)


def board_texture(scene, pattern=None, size=BOARD_TEXTURE_PX):
    """RGB uint8: the (moved, turned) pattern in black on the white board."""
    pattern = P.resolve(scene.pattern) if pattern is None else pattern
    gray = pattern.texture(size, P.BOARD_SIZE, scene.texture_offset, scene.texture_rotation)
    return np.repeat(gray[..., None], 3, axis=2)


def scene_background(scene, size=BACKGROUND_TEXTURE_PX):
    """RGB uint8 Perlin texture of the background plane."""
    bg = scene.background
    return background_texture(size, bg['colours'], bg['cells'], bg['seed'])


def texture_to_plane(size, extent):
    """3x3: texture pixel (col, row, 1), centres at integers -> plane (x, y, 1) in metres."""
    s = extent / size
    return np.array([[s, 0, s / 2 - extent / 2], [0, -s, extent / 2 - s / 2], [0, 0, 1.0]])
