"""A scene: where the robot, camera, board, texture, start dot and background are.

`sample_scene(seed, tau, pattern)` draws one with the ranges of docs/design.md section 4 from
numpy's Generator(PCG64(seed)): every quantity is nominal + tau * U(-r, r). A draw that puts
a board corner out of the image, the start dot out of the joint range, or the image past the
background plane is drawn again from the same generator, so seed and tau fix the scene bit
for bit. Camera matrices follow OpenGL (what pybullet's getCameraImage takes); pixels have
their centres at integer coordinates, row 0 at the top.
"""
import dataclasses

import numpy as np

from rlp_description import kinematics as K

from .geometry import ray_plane, rot_y, rot_z, rpy_matrix, world_to_base
from .patterns import BOARD_SIZE

# Nominal scene (docs/design.md section 4)
BASE_POSITION = np.array([0.0, 0.0, 0.0])
BOARD_CENTRE = np.array([0.8, 0.0, K.TILT_HEIGHT])
CAMERA_POSITION = np.array([0.0, 0.25, 0.35])
CAMERA_FOV_DEG = 55.0              # vertical
NEAR, FAR = 0.05, 5.0
LASER_START = np.array([-0.15, 0.15])   # plane coordinates (x right, y up seen from the robot)
DOT_RADIUS = 0.015
# Behind the board, centred where the camera looks through it (the view points down).
# 3 m: at tau = 1 the image corners reach 2.1 m apart on that plane, and a
# renderer's clear colour showing there would look like board to PRR's plane mask.
BACKGROUND_CENTRE = np.array([1.1, -0.4, -0.28])
BACKGROUND_SIZE = 3.0
# board axes in the world at zero rotation: x_p = -y_world, y_p = +z_world, normal = -x_world
BOARD_AXES = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

# Randomization half-ranges r at tau = 1
R_BASE_POS, R_BASE_YAW = 0.05, np.radians(10)
R_CAM_POS, R_CAM_ANGLE = 0.05, np.radians(5)
R_BOARD_POS, R_BOARD_ANGLE = 0.05, np.radians(15)
R_TEX_POS, R_TEX_ANGLE = 0.04, np.radians(180)
R_LASER = 0.05
FIXED_BACKGROUND = dict(colours=((62, 72, 84), (118, 100, 74)), cells=4, seed=7)


@dataclasses.dataclass
class Scene:
    seed: int
    tau: float
    pattern: str
    base_position: np.ndarray      # world, m
    base_yaw: float                # rad
    camera_position: np.ndarray    # world, m
    camera_rpy: np.ndarray         # roll, pitch, yaw offsets from the nominal look-at, rad
    board_position: np.ndarray     # world, m (board centre)
    board_angles: np.ndarray       # rotation about world y, then world z, rad
    texture_offset: np.ndarray     # pattern offset in plane coordinates, m
    texture_rotation: float        # pattern rotation about the board normal, rad
    laser_start: np.ndarray        # initial dot in plane coordinates, m
    background: dict               # colours (2 RGB), cells, seed
    width: int = 96
    height: int = 96

    # ---- derived geometry -------------------------------------------------------------
    @property
    def board_rotation(self):
        """Columns: plane x axis, plane y axis, board normal (towards the robot), world."""
        return rot_z(self.board_angles[1]) @ rot_y(self.board_angles[0]) @ BOARD_AXES

    def plane_to_world(self, xy):
        """Plane coordinates (..., 2) -> world points (..., 3)."""
        r = self.board_rotation
        xy = np.asarray(xy, float)
        return self.board_position + xy[..., :1] * r[:, 0] + xy[..., 1:2] * r[:, 1]

    def world_to_plane(self, p):
        r = self.board_rotation
        d = np.asarray(p, float) - self.board_position
        return np.stack([d @ r[:, 0], d @ r[:, 1]], axis=-1)

    @property
    def camera_rotation(self):
        """Columns: the eye's right, up and backward axes in the world (OpenGL eye frame)."""
        f = BOARD_CENTRE - CAMERA_POSITION
        f /= np.linalg.norm(f)
        s = np.cross(f, [0.0, 0.0, 1.0])
        s /= np.linalg.norm(s)
        u = np.cross(s, f)
        # body frame x forward, y left, z up; roll/pitch/yaw offsets are applied in it
        body = np.stack([f, -s, u], axis=1) @ rpy_matrix(*self.camera_rpy)
        return np.stack([-body[:, 1], body[:, 2], -body[:, 0]], axis=1)

    def view_matrix(self):
        """4x4 world -> eye (OpenGL), row-major numpy; pybullet wants .T.ravel()."""
        r = self.camera_rotation
        v = np.eye(4)
        v[:3, :3] = r.T
        v[:3, 3] = -r.T @ self.camera_position
        return v

    def projection_matrix(self):
        """4x4 OpenGL perspective projection (vertical FOV, square pixels)."""
        f = 1.0 / np.tan(np.radians(CAMERA_FOV_DEG) / 2)
        aspect = self.width / self.height
        return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0],
                         [0, 0, (FAR + NEAR) / (NEAR - FAR), 2 * FAR * NEAR / (NEAR - FAR)],
                         [0, 0, -1, 0]])

    def intrinsics(self):
        """3x3 matrix mapping eye (x, y, z) to homogeneous pixels (u w, v w, w), w = -z."""
        f = 1.0 / np.tan(np.radians(CAMERA_FOV_DEG) / 2) * self.height / 2
        # The exact principal point is (W/2 - 0.5, H/2 - 0.5); pybullet's TinyRenderer samples
        # pixel (col, row) half a pixel off that (at the corner of its bottom-up grid), so the
        # picture it draws from these matrices sits at (W/2, H/2 - 1). We follow pybullet.
        cx, cy = self.width / 2, self.height / 2 - 1.0
        return np.array([[f, 0, -cx], [0, -f, -cy], [0, 0, -1.0]])

    def project(self, p):
        """World points (..., 3) -> pixels (..., 2) and depth in front of the camera (...)."""
        r = self.camera_rotation
        eye = (np.asarray(p, float) - self.camera_position) @ r
        h = eye @ self.intrinsics().T
        return h[..., :2] / h[..., 2:], h[..., 2]

    def plane_homography(self, centre, axes):
        """3x3 homography: plane coordinates (x, y, 1) of a plane -> image pixels."""
        r = self.camera_rotation
        m = np.stack([axes[:, 0], axes[:, 1], centre - self.camera_position], axis=1)
        return self.intrinsics() @ r.T @ m

    def board_homography(self):
        return self.plane_homography(self.board_position, self.board_rotation)

    def background_homography(self):
        return self.plane_homography(BACKGROUND_CENTRE, BOARD_AXES)

    def board_corners(self):
        h = BOARD_SIZE / 2
        return self.plane_to_world(np.array([[-h, h], [h, h], [h, -h], [-h, -h]]))

    def initial_joints(self):
        """Joint angles that put the beam on laser_start."""
        target = world_to_base(self.plane_to_world(self.laser_start),
                                 self.base_position, self.base_yaw)
        return K.inverse(target)

    def valid(self):
        """Whole board in view, start dot reachable, background behind every pixel."""
        uv, depth = self.project(self.board_corners())
        if np.any(depth <= 0) or np.any(uv < -0.5) or np.any(uv > [self.width - 0.5,
                                                                   self.height - 0.5]):
            return False
        if not K.within_limits(*self.initial_joints()):
            return False
        corners = np.array([[-0.5, -0.5], [self.width - 0.5, -0.5],
                            [self.width - 0.5, self.height - 0.5], [-0.5, self.height - 0.5]])
        rays = self.pixel_rays(corners)
        t, hit = ray_plane(self.camera_position, rays, BACKGROUND_CENTRE, BOARD_AXES[:, 2])
        local = (hit - BACKGROUND_CENTRE) @ BOARD_AXES[:, :2]
        return bool(np.all(np.isfinite(t)) and np.all(np.abs(local) < BACKGROUND_SIZE / 2))

    def pixel_rays(self, uv):
        """Unit world directions of the rays through pixels (..., 2)."""
        k_inv = np.linalg.inv(self.intrinsics())
        uv = np.asarray(uv, float)
        eye = np.concatenate([uv, np.ones(uv.shape[:-1] + (1,))], axis=-1) @ k_inv.T
        d = eye @ self.camera_rotation.T
        return d / np.linalg.norm(d, axis=-1, keepdims=True)


def sample_scene(seed, tau=0.0, pattern='circle', width=96, height=96, max_draws=1000):
    """Draw a scene at randomization level tau in [0, 1] from Generator(PCG64(seed))."""
    tau = float(np.clip(tau, 0.0, 1.0))
    rng = np.random.Generator(np.random.PCG64(seed))
    for _ in range(max_draws):
        def u(r, n=None):
            return tau * rng.uniform(-r, r, n)
        s = Scene(
            seed=int(seed), tau=tau, pattern=str(pattern),
            base_position=BASE_POSITION + u(R_BASE_POS, 3), base_yaw=float(u(R_BASE_YAW)),
            camera_position=CAMERA_POSITION + u(R_CAM_POS, 3), camera_rpy=u(R_CAM_ANGLE, 3),
            board_position=BOARD_CENTRE + u(R_BOARD_POS, 3), board_angles=u(R_BOARD_ANGLE, 2),
            texture_offset=u(R_TEX_POS, 2), texture_rotation=float(u(R_TEX_ANGLE)),
            laser_start=LASER_START + u(R_LASER, 2),
            background=_background(rng, tau), width=int(width), height=int(height))
        if s.valid():
            return s
    raise RuntimeError(f'no valid scene in {max_draws} draws (seed {seed}, tau {tau})')


def _background(rng, tau):
    # drawn every time so the generator's stream does not depend on tau being zero
    colours = rng.uniform(20, 150, (2, 3)).round()
    cells = int(rng.integers(2, 9))
    seed = int(rng.integers(0, 2 ** 31))
    if tau <= 0.0:
        return dict(FIXED_BACKGROUND)
    return dict(colours=tuple(map(tuple, colours)), cells=cells, seed=seed)
