"""The reference set of image statistics: natural photographs seen through the robot's pipeline.

The photographs ship inside scikit-image's wheel (nothing is downloaded). Each is cut into square
crops, resized to the camera's render size and passed through
:meth:`mbnav.nav.vision.Vision.process` as if it were a render, so its numbers
(:mod:`mbnav.analysis.imagestats`: spectrum slope, contrast) are measured exactly as a world's
views are (:func:`mbnav.measure.views.world_stats`). scikit-image is imported only inside
:func:`reference_photos`.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from mbnav.config import fail

#: Reference photographs: scikit-image loader, file in its data folder, RGB (else grey).
PHOTOS = {
    "astronaut": ("astronaut", "astronaut.png"),
    "camera": ("camera", "camera.png"),
    "coffee": ("coffee", "coffee.png"),
    "chelsea": ("chelsea", "chelsea.png"),
    "rocket": ("rocket", "rocket.jpg"),
    "stereo_motorcycle": ("stereo_motorcycle", "motorcycle_left.png"),
    "clock": ("clock", "clock_motion.png"),
    "coins": ("coins", "coins.png"),
    "grass": ("grass", "grass.png"),
    "gravel": ("gravel", "gravel.png"),
    "brick": ("brick", "brick.png"),
}
#: The reference set: photographs of scenes and objects, each taken whole (one square crop),
#: as a camera view is. The surface textures (grass, gravel, brick) fill the frame with one
#: fine pattern, so their slope is far flatter (about -0.3); they are reported apart.
SCENES = ("astronaut", "camera", "coffee", "chelsea", "rocket", "stereo_motorcycle", "clock",
          "coins")
SURFACES = ("grass", "gravel", "brick")


def _crops(img: np.ndarray, tiles: int) -> list[np.ndarray]:
    """Non-overlapping square crops: side min(H, W) // tiles, centred, a tiles x k grid."""
    h, w = img.shape[:2]
    side = min(h, w) // tiles
    ny, nx = h // side, w // side
    y0, x0 = (h - ny * side) // 2, (w - nx * side) // 2
    return [img[y0 + i * side:y0 + (i + 1) * side, x0 + j * side:x0 + (j + 1) * side]
            for i in range(ny) for j in range(nx)]


def reference_photos(vision, render_size: int = 48, tiles: int = 1,
                     names=SCENES) -> dict[str, np.ndarray]:
    """Views of natural photographs shipped in scikit-image's wheel, measured like renders.

    Each photo (RGB; a grey one copied into the three channels) is cut into non-overlapping
    square crops of side min(H, W) // ``tiles`` (centred grid), each crop resized to
    ``render_size`` x ``render_size`` with ``cv2.INTER_AREA`` (the camera's render size, 48 by
    default) and passed through ``vision.process`` as if it were a render. Returns
    {photo name: (n_crops, size, size) uint8 views}. Only photos whose file lies in scikit-image's
    data folder are read (nothing is downloaded); the others are left out. ``names=None``: every
    photo in :data:`PHOTOS`, the surfaces too.
    """
    import skimage.data

    if int(tiles) != tiles or tiles < 1:
        raise fail("tiles", tiles, "a positive integer")
    vision.check_render_size(render_size)
    folder = Path(skimage.data.__file__).parent
    out = {}
    for name in PHOTOS if names is None else names:
        if name not in PHOTOS:
            raise fail("photo", name, f"one of {sorted(PHOTOS)}")
        loader, file = PHOTOS[name]
        if not (folder / file).is_file():
            continue
        img = getattr(skimage.data, loader)()
        img = img[0] if isinstance(img, tuple) else img            # stereo pair: left image
        img = np.repeat(img[:, :, None], 3, axis=2) if img.ndim == 2 else img[:, :, :3]
        img = np.ascontiguousarray(img, np.uint8)
        out[name] = np.array([vision.process(cv2.resize(c, (render_size, render_size),
                                                        interpolation=cv2.INTER_AREA))
                              for c in _crops(img, int(tiles))], np.uint8)
    return out
