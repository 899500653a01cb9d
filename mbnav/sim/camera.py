"""The robot's forward camera: view and projection matrices, TinyRenderer image.

The camera sits on the robot's vertical axis at ``height`` metres and looks along the heading θ
(horizontal, no tilt); "up" is +z. Images are square, so PyBullet's ``computeProjectionMatrixFOV``
(which takes the *vertical* field of view) gives the same horizontal field of view ``fov_deg``.
Column 0 of the image is the leftmost column of the robot's view (the side at θ + fov/2);
row 0 is the top. Renders use ``ER_TINY_RENDERER`` with ``shadow=0`` and a directional light.

The light's direction (``light_direction``), its ambient coefficient (``ambient``) and the
camera's ``height`` are attributes, :data:`LIGHT_DIRECTION`, 0.85 and the given height at first.
:meth:`Camera.changed` alters them for a while (a test under other light, or with the camera
higher, than training), then puts back what was there.
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np
import pybullet as p

from mbnav.config import fence

NEAR, FAR = 0.05, 30.0
# Mostly ambient light with a weak directional part: flat colours stay close to their values
# (windows bright, pictures near black or white) while faces of different orientation still differ.
LIGHT_DIRECTION = (0.5, 0.3, 0.8)
LIGHT = {"lightAmbientCoeff": 0.85, "lightDiffuseCoeff": 0.2, "lightSpecularCoeff": 0.0}


class Camera:
    def __init__(self, client: int, size: int = 48, fov_deg: float = 90.0, height: float = 0.6):
        fence("camera.fov_deg", fov_deg, "fov_deg")          # the values are kept as given
        fence("camera.render_size", size, "render_size")
        fence("camera.camera_height", height, "camera_height")
        self.client, self.size, self.fov_deg, self.height = client, int(size), fov_deg, height
        self.light_direction = LIGHT_DIRECTION
        self.ambient = LIGHT["lightAmbientCoeff"]
        self.projection = p.computeProjectionMatrixFOV(fov_deg, 1.0, NEAR, FAR,
                                                       physicsClientId=client)

    def view_matrix(self, x: float, y: float, theta: float):
        eye = [x, y, self.height]
        target = [x + math.cos(theta), y + math.sin(theta), self.height]
        return p.computeViewMatrix(eye, target, [0, 0, 1], physicsClientId=self.client)

    def render(self, x: float, y: float, theta: float) -> np.ndarray:
        """(size, size, 3) uint8 RGB image from pose (x, y, θ)."""
        _, _, rgba, _, _ = p.getCameraImage(
            self.size, self.size, self.view_matrix(x, y, theta), self.projection,
            renderer=p.ER_TINY_RENDERER, shadow=0, lightDirection=self.light_direction,
            **{**LIGHT, "lightAmbientCoeff": self.ambient},
            flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=self.client)
        img = np.asarray(rgba, dtype=np.uint8).reshape(self.size, self.size, 4)
        return np.ascontiguousarray(img[:, :, :3])

    @contextmanager
    def changed(self, light_angle_deg: float = 0.0, ambient: float = 0.0, height: float = 0.0):
        """Within the block: the light's direction turned by ``light_angle_deg`` about z
        (counter-clockwise), ``ambient`` added to its ambient coefficient and ``height`` (m) to
        the camera's height; a zero leaves its attribute as it is. Afterwards (an error
        included) the three attributes are put back."""
        old = self.light_direction, self.ambient, self.height
        try:
            if light_angle_deg != 0.0:
                a = math.radians(light_angle_deg)
                lx, ly, lz = self.light_direction
                self.light_direction = (lx * math.cos(a) - ly * math.sin(a),
                                        lx * math.sin(a) + ly * math.cos(a), lz)
            if ambient != 0.0:
                self.ambient = self.ambient + ambient
            if height != 0.0:
                self.height = self.height + height
            yield self
        finally:
            self.light_direction, self.ambient, self.height = old
