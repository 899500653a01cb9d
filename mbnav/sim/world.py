"""World geometry: axis-aligned boxes, bounds, occupancy grid (pure numpy, no PyBullet).

A :class:`World` is the plain description that :mod:`mbnav.sim.build` turns into PyBullet bodies and
that planners and top-down maps read. Everything is an axis-aligned box in world coordinates
(x east, y north, z up, metres):

* ``obstacles`` - solid boxes the robot can hit (walls, furniture); they fill the occupancy grid;
* ``decor``     - visual-only panels (windows, pictures, rugs) with no collision shape;
* ``floor`` / ``ceiling`` - flat slabs (the floor is the only body a wheel may touch).

``bounds`` are the inner faces of the outer walls.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from mbnav.config import fail, invalid


@dataclass(frozen=True)
class Box:
    """Axis-aligned box ``[xmin, xmax] x [ymin, ymax] x [zmin, zmax]``, RGB colour in [0, 1]."""

    name: str
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    zmax: float
    rgb: tuple[float, float, float] = (0.5, 0.5, 0.5)
    zmin: float = 0.0
    material: str = "flat"  # surface pattern of a textured world (mbnav.sim.textures.MATERIALS)

    def __post_init__(self):
        if not (self.xmax > self.xmin and self.ymax > self.ymin and self.zmax > self.zmin):
            raise invalid("box", self.name, "must have xmax>xmin, ymax>ymin, zmax>zmin (it has "
                          f"x [{self.xmin}, {self.xmax}], y [{self.ymin}, {self.ymax}], "
                          f"z [{self.zmin}, {self.zmax}])")

    @property
    def center(self) -> tuple[float, float, float]:
        return ((self.xmin + self.xmax) / 2, (self.ymin + self.ymax) / 2,
                (self.zmin + self.zmax) / 2)

    @property
    def half_extents(self) -> tuple[float, float, float]:
        return ((self.xmax - self.xmin) / 2, (self.ymax - self.ymin) / 2,
                (self.zmax - self.zmin) / 2)

    def distance(self, x: float, y: float) -> float:
        """Euclidean distance in the floor plane from (x, y) to the box's footprint (0 inside)."""
        dx = max(self.xmin - x, 0.0, x - self.xmax)
        dy = max(self.ymin - y, 0.0, y - self.ymax)
        return float(np.hypot(dx, dy))


@dataclass
class World:
    """Geometry of one built world. ``bounds`` = (xmin, xmax, ymin, ymax) of the free interior."""

    name: str
    seed: int
    bounds: tuple[float, float, float, float]
    height: float
    obstacles: list[Box] = field(default_factory=list)
    decor: list[Box] = field(default_factory=list)
    floor_rgb: tuple[float, float, float] = (0.45, 0.42, 0.38)
    ceiling_rgb: tuple[float, float, float] | None = (0.85, 0.85, 0.85)
    rooms: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    #: ``None``: flat colours; else ``{"contrast": c, "texel": metres}`` (mbnav.sim.textures)
    texture: dict | None = None
    floor_material: str = "planks"
    ceiling_material: str = "ceiling"

    def inside(self, x: float, y: float, radius: float = 0.0) -> bool:
        """True when the disc of ``radius`` around (x, y) lies within the outer walls."""
        xmin, xmax, ymin, ymax = self.bounds
        return xmin + radius <= x <= xmax - radius and ymin + radius <= y <= ymax - radius

    def is_free(self, x: float, y: float, radius: float = 0.0) -> bool:
        """True when a disc of ``radius`` at (x, y) is inside the walls and touches no obstacle."""
        if not self.inside(x, y, radius):
            return False
        return all(b.distance(x, y) > radius for b in self.obstacles)

    def blocking(self, x: float, y: float, radius: float = 0.0) -> list[str]:
        """Names of obstacles that a disc of ``radius`` at (x, y) overlaps."""
        return [b.name for b in self.obstacles if b.distance(x, y) <= radius]

    def occupancy(self, resolution: float = 0.05, inflate: float = 0.0):
        """Occupancy grid of the interior.

        Returns ``(grid, (x0, y0), resolution)``: ``grid`` is bool ``(ny, nx)``, True where
        occupied; cell ``(i, j)`` has its centre at ``(x0 + (j + 0.5)·res, y0 + (i + 0.5)·res)``.
        Obstacles are grown by ``inflate`` metres and cells within ``inflate`` of the outer walls
        are occupied.
        """
        if resolution <= 0:
            raise fail("resolution", resolution, "> 0", as_typed=True)
        if inflate < 0:
            raise fail("inflate", inflate, ">= 0", as_typed=True)
        xmin, xmax, ymin, ymax = self.bounds
        nx = int(np.ceil((xmax - xmin) / resolution))
        ny = int(np.ceil((ymax - ymin) / resolution))
        xs = xmin + (np.arange(nx) + 0.5) * resolution
        ys = ymin + (np.arange(ny) + 0.5) * resolution
        X, Y = np.meshgrid(xs, ys)  # (ny, nx)
        grid = ((X < xmin + inflate) | (X > xmax - inflate) | (Y < ymin + inflate)
                | (Y > ymax - inflate))
        for b in self.obstacles:
            dx = np.maximum(np.maximum(b.xmin - X, 0.0), X - b.xmax)
            dy = np.maximum(np.maximum(b.ymin - Y, 0.0), Y - b.ymax)
            grid |= np.hypot(dx, dy) <= inflate
        return grid, (xmin, ymin), resolution

    def to_dict(self) -> dict:
        """JSON-serialisable description (for maps and result files)."""
        textured = self.texture is not None
        d = {
            "name": self.name,
            "seed": self.seed,
            "bounds": list(self.bounds),
            "height": self.height,
            "floor_rgb": list(self.floor_rgb),
            "ceiling_rgb": None if self.ceiling_rgb is None else list(self.ceiling_rgb),
            "rooms": {k: list(v) for k, v in self.rooms.items()},
            "obstacles": [_box_dict(b, textured) for b in self.obstacles],
            "decor": [_box_dict(b, textured) for b in self.decor],
        }
        if textured:  # flat worlds keep the description (and cache digests) they always had
            d.update(texture=dict(self.texture), floor_material=self.floor_material,
                     ceiling_material=self.ceiling_material)
        return d


def _box_dict(b: Box, textured: bool = False) -> dict:
    d = asdict(b)
    d["rgb"] = [float(c) for c in b.rgb]
    if not textured:
        d.pop("material")
    return d
