"""The tussock world: an ant-like outdoor field of grass tussocks and bushes under open sky.

After the virtual tussock world of insect route-following studies (Baddeley et al. 2012, Ardin
et al. 2016), built from the package's axis-aligned boxes and drawn as one textured mesh
(:func:`mbnav.sim.build.build_textured`). Metres, x east, y north:

* **field**: bounds [-10, 10] x [-10, 10] (no walls; the floor slab reaches 0.5 m further), flat
  ground of ``grass`` (soft mottling and darker patches of 0.5-2 m, :mod:`mbnav.sim.textures`);
* **tussocks and bushes** (obstacles, so the robot collides with them): ``n_tussocks`` scattered
  over the field plus ``density`` per m² in the 2 m wide bands along both sides of every trail
  (below). Each is a cluster of one or two boxes (bushes: two), all named ``tussock_<k>`` or
  ``bush_<k>`` (a collision names the clump): tussocks 0.1-0.4 m across and 0.1-0.6 m tall,
  below the camera (0.6 m); a third of the clumps (``BUSH_FRACTION``) are bushes 0.7-1.5 m across
  and 0.7-1.5 m tall, which rise above the camera and break the horizon where they stand near the
  robot, as tussocks do for an ant's eye 1 cm above the ground; dark olive to brown (grey level
  0.08-0.35);
* **trails**: the waypoints of :data:`TRAILS`, the world's own data (mbnav.nav.routes plans
  them into routes of the same names). No tussock's footprint comes within
  :data:`TRAIL_GAP` of a trail's polyline, so the robot (radius 0.28 m) drives them through gaps
  in the clutter, 0.1 m or more from every box, on every seed. A clump's centre lies at least
  TRAIL_GAP plus the largest core's half-diagonal (1.06 m), 1.86 m in all, from every trail;
* **skyline**: a square ring of 12 decor panels (visual only), three per side at distances
  ``skyline_radius`` + 0, 0.8 and 1.6 m (shuffled per side), 4-6.5 m tall, overlapping their
  neighbours by 2 m, reaching 1 m below the ground so that no sky shows between the floor's
  edge and their foot. Their ``treeline`` texture paints dark tree crowns over hills, up to
  45-100 % of the panel's height, with light sky in the notches; above the panels the
  renderer's background (white) is the sky. From anywhere on the
  trails the farthest panel corner lies within the camera's 30 m far plane.
* no ceiling (``ceiling_rgb=None``).

``seed`` draws the clutter, the panel order and every texture, deterministically.

``version=2`` (Python only, not the default: docs/suite.md) draws the same clutter with other
looks: a skyline of groves 3-9 m wide on 7-10 m panels (``groves``), up to :data:`N_LANDMARKS`
landmark trees (decor: a trunk and a 1.6-2.6 m crown up to 5-8.5 m) between the floor's edge and
the nearest panels, ``meadow`` ground with 1-3 m light and dark patches, and tussocks from dark
brown to pale straw (grey 0.10-0.60).
"""

from __future__ import annotations

import math

import numpy as np

from mbnav.config import fail
from mbnav.sim.world import Box, World
from mbnav.sim.worlds import register_world

HALF = 10.0  # m: the field is [-HALF, HALF]²
FLOOR_MARGIN = 0.5  # m the floor slab reaches beyond the bounds (mbnav.sim.build._shell)
#: Trails kept free of clutter: name -> waypoints (x, y) in m, planned into routes of the same
#: names by mbnav.nav.routes. A blind robot drives east from either start and ends ~6 m from the
#: end, if no tussock stops it first.
#: * tussock_east: east, north-north-east, east, north; 9.5 m of polyline, three turns.
#: * tussock_north: east, north-north-east, east-north-east, north; 9.6 m, three turns.
TRAILS: dict[str, tuple[tuple[float, float], ...]] = {
    "tussock_east": ((-4.0, -4.0), (-2.0, -4.0), (-1.0, -1.5), (1.5, -1.0), (2.0, 1.2)),
    "tussock_north": ((-6.0, 2.0), (-3.5, 2.0), (-2.5, 4.3), (0.0, 5.0), (0.3, 7.0)),
}
#: Length range (m) of a random route in this world (route=random, route.length null), and the
#: longest range it can hold.
ROUTE_LENGTH, ROUTE_LENGTH_LIMIT = (6.0, 20.0), (2.0, 40.0)
#: Closest distance (m) from a trail's polyline to any clutter footprint. Pure pursuit cuts the
#: inside of a trail's corners by up to ~0.3 m; the robot needs 0.28 m plus the planner's margin.
TRAIL_GAP = 0.8
BAND = 2.0  # m: width of the band along each side of a trail where ``density`` applies
SKYLINE_STAGGER = (0.0, 0.8, 1.6)  # m beyond skyline_radius, one panel each per side
#: The field's looks by version (the clutter's layout is the same in both, so a random route
#: is too): the skyline panels' height range (m) and texture, the ground's texture and the
#: tussocks' grey-level range. 1 (the default): a low treeline of 0.8-3 m crowns that the
#: robot's 7x7 blur smooths into a nearly even band, softly mottled ``grass``, dark tussocks;
#: 2 (an alternative, not the default: on the suite's tuning split perfect memory found 10 of 20
#: instances valid against 12, docs/suite.md): tall panels of groves 3-9 m wide over low hills
#: (``groves``), ``meadow`` ground with 1-3 m light and dark patches, tussocks from dark to
#: pale straw, landmark trees.
LOOKS = {1: {"skyline": ((4.0, 6.5), "treeline"), "floor": "grass", "tussock": (0.12, 0.35)},
         2: {"skyline": ((7.0, 10.0), "groves"), "floor": "meadow", "tussock": (0.10, 0.60)}}
VERSION = 1
SKYLINE_HEIGHT = LOOKS[VERSION]["skyline"][0]  # m: range of the default panels' heights
#: Landmark trees (decor, visual only) between the floor's edge and the skyline: a trunk and a
#: crown each, their centres at least LANDMARK_SPACING m apart. Sizes in m, uniform.
N_LANDMARKS = 8
LANDMARK_CROWN_WIDTH, LANDMARK_CROWN = (1.6, 2.6), ((1.5, 3.0), (5.0, 8.5))  # bottom, top
LANDMARK_TRUNK = (0.3, 0.5)
LANDMARK_SPACING = 4.0
#: Defaults of the generator's knobs.
N_TUSSOCKS, DENSITY, SKYLINE_RADIUS = 180, 0.3, 13.5
TEXTURE_CONTRAST, TEXEL_SIZE = 1.0, 0.04
FLOOR = (0.40, 0.38, 0.28)
SKY_PANEL = (0.55, 0.57, 0.55)
#: Sizes (m) of the clumps: width (across) and height ranges, uniform.
TUSSOCK_WIDTH, TUSSOCK_HEIGHT = (0.1, 0.4), (0.1, 0.6)
BUSH_WIDTH, BUSH_HEIGHT = (0.7, 1.5), (0.7, 1.5)
BUSH_FRACTION = 0.35
#: Largest half-diagonal of a clump's core: cores are drawn this much further from the trails.
_CORE_REACH = max(TUSSOCK_WIDTH[1], BUSH_WIDTH[1]) / math.sqrt(2)


def trail_points(name: str) -> np.ndarray:
    """(K, 2) waypoints of the trail ``name`` (:data:`TRAILS`)."""
    return np.asarray(TRAILS[name], float)


def _seg_distance(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from each point (P, 2) to the polyline (K, 2)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    ap = p[:, None, :] - a[None]
    u = np.clip((ap * ab[None]).sum(-1) / (ab**2).sum(-1)[None], 0.0, 1.0)
    d = p[:, None, :] - (a[None] + u[..., None] * ab[None])
    return np.hypot(d[..., 0], d[..., 1]).min(axis=1)


def _trail_distance(p: np.ndarray) -> np.ndarray:
    return np.min([_seg_distance(p, trail_points(t)) for t in TRAILS], axis=0)


def _check(name: str, value, ok: bool, allowed: str) -> None:
    if not ok:
        raise fail(name, value, allowed, as_typed=True)


def _clump(rng, k: int, x: float, y: float, bush: bool,
           grey: tuple[float, float] = LOOKS[VERSION]["tussock"]) -> list[Box]:
    """One tussock (1-3 boxes) or bush (2-3 boxes) centred near (x, y)."""
    if bush:
        w, h = rng.uniform(*BUSH_WIDTH), rng.uniform(*BUSH_HEIGHT)
        g = rng.uniform(0.08, 0.2)
        rgb = (g * 0.8, g * 1.1, g * 0.6)
        name, mat, parts = f"bush_{k:03d}", "bush", 2
    else:
        w, h = rng.uniform(*TUSSOCK_WIDTH), rng.uniform(*TUSSOCK_HEIGHT)
        g = rng.uniform(*grey)
        rgb = (g * 1.05, g, g * 0.6)
        name, mat, parts = f"tussock_{k:03d}", "tussock", int(rng.integers(1, 3))
    rgb = tuple(float(np.clip(c, 0.0, 1.0)) for c in rgb)
    out = [Box(name, x - w / 2, x + w / 2, y - w / 2, y + w / 2, h, rgb, material=mat)]
    for _ in range(parts - 1):  # smaller, lower lobes around the core, of the same name
        s = w * rng.uniform(0.5, 0.8)
        ang = rng.uniform(0, 2 * math.pi)
        cx, cy = x + 0.4 * w * math.cos(ang), y + 0.4 * w * math.sin(ang)
        out.append(Box(name, cx - s / 2, cx + s / 2, cy - s / 2, cy + s / 2,
                       h * rng.uniform(0.5, 0.85), rgb, material=mat))
    return out


def _clutter(rng, n_tussocks: int, density: float,
             grey: tuple[float, float] = LOOKS[VERSION]["tussock"]) -> list[Box]:
    """Clumps uniform over the field, then ``density`` per m² in the bands along the trails."""
    lo, hi = -HALF + 0.3, HALF - 0.3
    centres = []
    while len(centres) < n_tussocks:  # uniform, off the trails
        p = rng.uniform(lo, hi, size=(2 * n_tussocks, 2))
        keep = p[_trail_distance(p) > TRAIL_GAP + _CORE_REACH]
        centres += [tuple(q) for q in keep[: n_tussocks - len(centres)]]
    band_area = sum(2 * BAND * float(np.hypot(*np.diff(trail_points(t), axis=0).T).sum())
                    for t in TRAILS)
    n_band = int(round(density * band_area))
    band = []
    while len(band) < n_band:
        p = rng.uniform(lo, hi, size=(4000, 2))
        d = _trail_distance(p)
        keep = p[(d > TRAIL_GAP + _CORE_REACH) & (d < TRAIL_GAP + BAND)]
        band += [tuple(q) for q in keep[: n_band - len(band)]]
    boxes = []
    for k, (x, y) in enumerate(centres + band):
        boxes += _clump(rng, k, float(x), float(y), bush=bool(rng.random() < BUSH_FRACTION),
                        grey=grey)
    # cores keep TRAIL_GAP by construction; lobes that reach into a trail's gap are dropped
    samples = _trail_samples()
    return [b for b in boxes if _footprint_distance(b, samples) > TRAIL_GAP]


def _trail_samples(step: float = 0.02) -> np.ndarray:
    """Points every ``step`` m along every trail's polyline, (N, 2)."""
    out = []
    for t in TRAILS:
        poly = trail_points(t)
        for a, c in zip(poly[:-1], poly[1:], strict=True):
            s = np.linspace(0.0, 1.0, max(2, int(np.hypot(*(c - a)) / step) + 1))[:, None]
            out.append(a[None] + s * (c - a)[None])
    return np.concatenate(out)


def _footprint_distance(b: Box, pts: np.ndarray) -> float:
    """Smallest floor-plane distance from the points (N, 2) to the box's footprint."""
    dx = np.maximum(np.maximum(b.xmin - pts[:, 0], 0.0), pts[:, 0] - b.xmax)
    dy = np.maximum(np.maximum(b.ymin - pts[:, 1], 0.0), pts[:, 1] - b.ymax)
    return float(np.hypot(dx, dy).min())


def _skyline(rng, radius: float, version: int = VERSION) -> list[Box]:
    """Twelve tall, thin skyline panels facing the field, three per side, staggered in depth."""
    heights, material = LOOKS[version]["skyline"]
    t = 0.05
    reach = radius + SKYLINE_STAGGER[-1] + 0.5  # each side spans past the corners
    edges = np.linspace(-reach, reach, 4)
    out = []
    for side in ("north", "south", "east", "west"):
        depth = rng.permutation(SKYLINE_STAGGER)
        for i in range(3):
            a, b = edges[i] - 1.0, edges[i + 1] + 1.0  # overlap their neighbours
            r = radius + float(depth[i])
            top = float(rng.uniform(*heights))
            name = f"skyline_{side}_{i}"
            if side == "north":
                box = Box(name, a, b, r, r + t, top, SKY_PANEL, zmin=-1.0, material=material)
            elif side == "south":
                box = Box(name, a, b, -r - t, -r, top, SKY_PANEL, zmin=-1.0, material=material)
            elif side == "east":
                box = Box(name, r, r + t, a, b, top, SKY_PANEL, zmin=-1.0, material=material)
            else:
                box = Box(name, -r - t, -r, a, b, top, SKY_PANEL, zmin=-1.0, material=material)
            out.append(box)
    return out


def _landmarks(rng, n: int, radius: float) -> list[Box]:
    """``n`` landmark trees in the ring between the floor's edge and the nearest skyline panels
    (Chebyshev distance from the centre, as the field is square): a dark trunk and a crown of
    ``bush`` leaves each, at angles drawn uniformly, kept LANDMARK_SPACING m apart. Fewer where
    the ring is too narrow for a crown (``skyline_radius`` below about 12.2 m: none)."""
    inner, outer = HALF + FLOOR_MARGIN + 0.05, radius - 0.05
    out: list[Box] = []
    centres: list[tuple[float, float]] = []
    for k in range(n):
        w = float(rng.uniform(*LANDMARK_CROWN_WIDTH))
        lo, hi = inner + w / 2, outer - w / 2
        bottom, top = (float(rng.uniform(*r)) for r in LANDMARK_CROWN)
        trunk, g, ang = float(rng.uniform(*LANDMARK_TRUNK)), float(rng.uniform(0.06, 0.16)), \
            float(rng.uniform(0.0, 2 * math.pi))
        if hi < lo:
            continue
        r = float(rng.uniform(lo, hi))
        c, s_ = math.cos(ang), math.sin(ang)
        x, y = r * c / max(abs(c), abs(s_)), r * s_ / max(abs(c), abs(s_))  # on the square ring
        if any(math.hypot(x - p, y - q) < LANDMARK_SPACING for p, q in centres):
            continue
        centres.append((x, y))
        name = f"landmark_{k:02d}"
        out.append(Box(f"{name}_trunk", x - trunk / 2, x + trunk / 2, y - trunk / 2,
                       y + trunk / 2, bottom + 0.2, (g * 1.2, g, g * 0.7), material="tussock"))
        out.append(Box(name, x - w / 2, x + w / 2, y - w / 2, y + w / 2, top,
                       (g * 0.8, g * 1.1, g * 0.6), zmin=bottom, material="bush"))
    return out


def tussocks(seed: int = 0, n_tussocks: int = N_TUSSOCKS, density: float = DENSITY,
             skyline_radius: float = SKYLINE_RADIUS, texture_contrast: float = TEXTURE_CONTRAST,
             texel_size: float = TEXEL_SIZE, version: int = VERSION,
             n_landmarks: int | None = None) -> World:
    """The tussock field of ``seed`` (deterministic); see the module docstring.

    ``n_tussocks``: clumps scattered over the field (an integer in [1, 2000]); ``density``:
    further clumps per m² along the trails (in [0, 5]); ``skyline_radius``: distance (m) of the
    nearest treeline panels from the centre, outside the field and its floor (in (10.5, 14]);
    ``texture_contrast`` and ``texel_size`` as in the textured apartment; ``version``: the
    field's looks (:data:`LOOKS`; 1, the default, is the field as it always was);
    ``n_landmarks``: landmark trees drawn beyond the field (an integer in [0, 40]; None:
    :data:`N_LANDMARKS` in version 2, none in version 1). Python only: the config keys are
    those of conf/world/tussocks.yaml."""
    _check("n_tussocks", n_tussocks, isinstance(n_tussocks, int | np.integer)
           and not isinstance(n_tussocks, bool) and 1 <= n_tussocks <= 2000,
           "an integer in [1, 2000]")
    _check("density", density, isinstance(density, int | float) and 0.0 <= density <= 5.0,
           "a number in [0, 5] (clumps per m² along the trails)")
    edge = HALF + FLOOR_MARGIN
    _check("skyline_radius", skyline_radius, isinstance(skyline_radius, int | float)
           and edge < skyline_radius <= 14.0,
           f"in ({edge:g}, 14] m: outside the field and its floor (half-width {edge:g} m) and "
           "within the camera's far plane")
    for name, val, lo, hi in (("texture_contrast", texture_contrast, 0.0, 3.0),
                              ("texel_size", texel_size, 0.005, 0.2)):
        _check(name, val, isinstance(val, int | float) and lo <= val <= hi, f"in [{lo}, {hi}]")
    _check("version", version, version in LOOKS and not isinstance(version, bool),
           f"one of {', '.join(map(str, LOOKS))}")
    n_landmarks = (N_LANDMARKS if version >= 2 else 0) if n_landmarks is None else n_landmarks
    _check("n_landmarks", n_landmarks, isinstance(n_landmarks, int | np.integer)
           and not isinstance(n_landmarks, bool) and 0 <= n_landmarks <= 40,
           "an integer in [0, 40]")
    rng = np.random.default_rng(seed)
    obstacles = _clutter(rng, int(n_tussocks), float(density), LOOKS[version]["tussock"])
    decor = _skyline(rng, float(skyline_radius), version)
    decor += _landmarks(rng, int(n_landmarks), float(skyline_radius))
    return World("tussocks", seed, (-HALF, HALF, -HALF, HALF), 9.0, obstacles, decor,
                 floor_rgb=FLOOR, ceiling_rgb=None,
                 texture={"contrast": float(texture_contrast), "texel": float(texel_size)},
                 floor_material=LOOKS[version]["floor"])


register_world("tussocks", tussocks, ("texture_contrast", "texel_size", "n_tussocks", "density",
                                      "skyline_radius"))
