"""The paper's visual pipeline: RGB render -> 33x33 grey, 7x7 box blur -> left/middle/right fields.

    rgb (H, W, 3) uint8 --cv2.resize(interpolation)--> (33, 33, 3)
        --cv2.cvtColor(RGB2GRAY)--> (33, 33)
        --cv2.blur(7x7)--> view (33, 33) uint8
    field_f = view[:, c_f : c_f + 22].reshape(-1)    (726 PNs, row-major)  with c = 0 / 5 / 11

``interpolation`` names the resize: ``"area"`` (the default: each output pixel averages its block of
the render, so fine texture does not alias) or ``"linear"`` (OpenCV's default bilinear, which the
authors used on 256x256 frames: it reads about 2x2 render pixels of every 7.8x7.8 block, so fine
texture aliases), or ``"nearest"``, ``"cubic"``, ``"lanczos4"``.

Column 0 is the leftmost column of the robot's view; row 0 is the top. The left field (columns 0-21)
sees the robot's left, the right field (11-32) its right, the middle field (5-26) straight ahead.

>>> v = Vision()
>>> f = v.fields(np.zeros((48, 48, 3), np.uint8))
>>> sorted(f), f["middle"].shape, f["middle"].dtype
(['left', 'middle', 'right'], (726,), dtype('uint8'))
"""

from __future__ import annotations

import cv2
import numpy as np

from mbnav.config import fail, fence, invalid

INTERPOLATIONS = {"area": cv2.INTER_AREA, "linear": cv2.INTER_LINEAR,
                  "nearest": cv2.INTER_NEAREST, "cubic": cv2.INTER_CUBIC,
                  "lanczos4": cv2.INTER_LANCZOS4}


class Vision:
    def __init__(self, size: int = 33, blur: int = 7, field_width: int = 22, left: int = 0,
                 middle: int = 5, right: int = 11, interpolation: str = "area"):
        if interpolation not in INTERPOLATIONS:
            raise fail("interpolation", interpolation, f"one of {sorted(INTERPOLATIONS)}")
        size, blur = fence("vision.size", size, "size"), fence("vision.blur", blur, "blur")
        if fence("vision.field_width", field_width, "field_width") > size:
            raise fail("field_width", field_width, f"an integer in [1, {size}]", as_typed=True)
        columns = {"left": left, "middle": middle, "right": right}
        for name, c in columns.items():
            if fence(f"vision.{name}", c, name) + field_width > size:
                raise invalid(name, c, f"field columns [{name}, {name}+field_width="
                              f"{field_width}) must fit in [0, {size}]", as_typed=True)
        self.size, self.blur, self.field_width = size, blur, int(field_width)
        self.columns = {name: int(c) for name, c in columns.items()}
        self.interpolation = interpolation
        self._flag = INTERPOLATIONS[interpolation]

    @property
    def n_pn(self) -> int:
        """PNs per field: size rows x field_width columns."""
        return self.size * self.field_width

    def settings(self) -> dict:
        out = {"size": self.size, "blur": self.blur, "field_width": self.field_width,
               **self.columns}
        if self.interpolation != "area":   # keeps the cache keys of area-resized views
            out["interpolation"] = self.interpolation
        return out

    def check_render_size(self, render_size: int) -> None:
        """ValueError unless renders of ``render_size`` pixels can be resized to the view."""
        if not render_size >= self.size:
            raise fail("camera.render_size", render_size, f">= vision.size={self.size}",
                       as_typed=True)

    def process(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 RGB -> (size, size) uint8 blurred grey view."""
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or min(rgb.shape[:2]) < self.size:
            raise fail("rgb.shape", rgb.shape, f"(H, W, 3) with H, W >= {self.size}",
                       as_typed=True)
        small = cv2.resize(rgb, (self.size, self.size), interpolation=self._flag)
        grey = cv2.cvtColor(small, cv2.COLOR_RGB2GRAY)
        return cv2.blur(grey, (self.blur, self.blur))

    def split(self, view: np.ndarray) -> dict[str, np.ndarray]:
        """(size, size) view -> {'left', 'middle', 'right'}: (size·field_width,) uint8 each."""
        w = self.field_width
        return {k: np.ascontiguousarray(view[:, c:c + w]).reshape(-1)
                for k, c in self.columns.items()}

    def fields(self, rgb: np.ndarray) -> dict[str, np.ndarray]:
        return self.split(self.process(rgb))
