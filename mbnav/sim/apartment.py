"""The apartment world: Rs_int's floor plan rebuilt from axis-aligned boxes.

Rooms (inner wall faces, metres; Rs_int's coordinates, see docs/controls.md):

============  ==================  ==================
room          x                   y
============  ==================  ==================
living room   [-2.03, 1.94]       [-4.12, 1.49]
kitchen       [-2.03, 0.44]       [ 1.49, 3.51]  (open to the living room past the counter)
entryway      [ 0.54, 1.94]       [ 1.59, 3.51]
bedroom       [-4.02, -2.13]      [-1.98, 1.49]
bathroom      [-4.02, -2.13]      [ 1.59, 3.51]
study         [-4.02, -2.13]      [-4.12, -2.08]
============  ==================  ==================

Interior walls run along x = -2.08 and y = 1.54 (and y = -2.03, x = 0.49) with doorways; the bedroom
doorway spans y in [0.45, 1.45]. Visual statistics follow an earlier prototype world in which
route following worked: light-grey walls (0.75 +- 0.05), a dark ceiling (0.3, so the wall tops
draw a skyline), six bright 1.1 x 1.2 m windows on the outer walls, ten
near-black (0.08) or near-white (0.95) pictures of 0.4-1.0 m hung at 1.0-1.7 m, dark furniture
(0.05-0.25) for sofa, TV cabinet, counters, shelves, wardrobe, cabinets and the dining table,
light bed, fridge and the other tables. No fine floor or ceiling texture (TinyRenderer would
alias it).

The seed varies colours, picture placement and a small jitter of movable furniture,
deterministically.
Furniture keeps clear of the routes in :mod:`mbnav.nav.route` (the robot's footprint, radius
0.28 m, stays at least 0.10 m from every box). Rs_int's exact furniture positions are not
available here; for the paper's driven route (east from (−1.0, −0.2), curving south to
(0.72, −3.07)) the living room's east side was moved as little as needed: the dining table
narrowed and moved east and 0.40 m north (x 0.75–1.55 → 1.05–1.60, y −0.60…0.40 → −0.20…0.80)
with its chairs, and is dark wood instead of light (with a light table straight ahead at the start,
perfect memory under cosine distance missed the first right turn on world seed 4: 0/6 trials;
dark: 36/36 over seeds 0–4), the sofa 0.12 m west (east end at x = 0.03, so it still blocks the
straight line from start to end), and the desk chair from in front of the desk (x 0.85–1.20) to
its south end.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mbnav.config import fence
from mbnav.sim.world import Box, World
from mbnav.sim.worlds import register_world

XMIN, XMAX, YMIN, YMAX = -4.02, 1.94, -4.12, 3.51
HEIGHT = 2.4
T = 0.05  # half wall thickness
# A ceiling darker than the walls keeps the wall-top "skyline" edge visible at every heading.
CEILING = (0.32, 0.30, 0.28)

# Interior wall segments: (name, axis, position, start, end); doorways are the gaps.
INTERIOR = [
    ("wall_bed_east_s", "x", -2.08, YMIN, -3.40),
    ("wall_bed_east_m", "x", -2.08, -2.50, 0.45),
    ("wall_bed_east_n", "x", -2.08, 1.45, 2.30),
    ("wall_bath_east_n", "x", -2.08, 3.10, YMAX),
    ("wall_bed_north", "y", 1.54, XMIN, -2.08),
    ("wall_study_north", "y", -2.03, XMIN, -2.08),
    ("wall_entry_west_s", "x", 0.49, 1.54, 2.00),
    ("wall_entry_west_n", "x", 0.49, 2.90, YMAX),
    ("wall_entry_south_w", "y", 1.54, 0.49, 0.90),
    ("wall_entry_south_e", "y", 1.54, 1.70, XMAX),
]

# Furniture: (name, xmin, xmax, ymin, ymax, height, tone, jitter) - tone "dark" or "light" or "mid".
FURNITURE = [
    ("counter", -1.75, -0.45, 1.40, 1.85, 0.95, "dark", 0.0),
    ("fridge", -2.00, -1.30, 2.85, 3.48, 1.80, "light", 0.0),
    ("kitchen_cabinet", -1.15, 0.40, 2.95, 3.50, 0.90, "dark", 0.0),
    ("sofa", -1.57, 0.03, -2.65, -1.95, 0.80, "dark", 0.0),
    ("coffee_table", -1.00, -0.25, -3.35, -2.95, 0.45, "light", 0.05),
    ("tv_cabinet", -1.35, 0.10, -4.12, -3.72, 0.60, "dark", 0.0),
    ("tv", -1.00, -0.25, -4.05, -3.95, 1.25, "dark", 0.0),
    ("dining_table", 1.05, 1.60, -0.20, 0.80, 0.75, "dark", 0.0),
    ("chair_east", 1.60, 1.90, 0.10, 0.45, 0.90, "mid", 0.03),
    ("chair_north", 1.15, 1.50, 0.90, 1.25, 0.90, "mid", 0.03),
    ("chair_south", 1.15, 1.50, -0.65, -0.30, 0.90, "mid", 0.03),
    ("desk", 1.30, 1.94, -3.30, -2.10, 0.75, "mid", 0.0),
    ("desk_chair", 1.45, 1.80, -3.65, -3.30, 0.90, "dark", 0.03),
    ("shelf_west", -2.03, -1.68, -1.60, -0.60, 1.80, "dark", 0.0),
    ("shelf_east", 1.60, 1.94, -1.70, -1.05, 1.80, "dark", 0.0),
    ("shelf_south", 0.55, 1.20, -4.12, -3.80, 1.80, "dark", 0.0),
    # A dark standing piece left of the west leg of the paper route (the counter is on its right):
    # it balances the near, dark counter so the lateral fields do not pull left on the straight.
    ("floor_lamp", -1.95, -1.60, -0.40, 0.05, 1.60, "dark", 0.03),
    ("plant_entry", 1.55, 1.85, 1.00, 1.30, 1.00, "plant", 0.03),
    ("plant_corner", -1.95, -1.65, -3.95, -3.65, 1.00, "plant", 0.03),
    ("bed", -4.00, -3.40, -1.98, -0.10, 0.55, "light", 0.0),
    ("wardrobe", -4.02, -3.45, 0.75, 1.45, 2.00, "dark", 0.0),
    ("nightstand", -2.45, -2.13, -1.98, -1.55, 0.55, "dark", 0.0),
    ("bathtub", -4.02, -3.20, 2.65, 3.51, 0.60, "light", 0.0),
    ("sink_cabinet", -2.90, -2.40, 3.10, 3.51, 0.90, "dark", 0.0),
    ("study_desk", -4.02, -3.40, -3.60, -2.40, 0.75, "mid", 0.0),
    ("study_cabinet", -2.80, -2.20, -4.12, -3.75, 1.20, "dark", 0.0),
    ("shoe_cabinet", 1.55, 1.94, 2.20, 3.30, 1.00, "dark", 0.0),
]

# Windows on outer walls: (wall, centre along the wall); 1.1 m wide, 1.2 m tall, bottom at 0.9 m.
WINDOWS = [("south", 1.00), ("east", -2.60), ("east", 0.00), ("north", -0.35),
           ("west", -0.35), ("west", 2.10)]

# Wall faces that may carry pictures: (face normal, fixed coordinate, start, end).
PICTURE_FACES = [
    ("+x", -2.03, -2.45, 0.40), ("-x", -2.13, -1.90, 0.40), ("+y", -1.98, -3.95, -2.20),
    ("-y", 1.49, -3.40, -2.20), ("+y", YMIN, -2.00, 0.40), ("-x", XMAX, -3.90, 1.40),
    ("+x", XMIN, -1.90, 0.20), ("-y", YMAX, -2.00, 0.40), ("+x", -2.03, 1.60, 2.25),
    ("-x", 0.44, 2.95, 3.45), ("+y", 1.59, -4.00, -2.20), ("-x", XMAX, 1.65, 3.45),
]

# Faces that always carry one picture (indices into PICTURE_FACES): the bedroom's north and east
# walls, the living room's east wall and the kitchen side of the bedroom wall (the routes face
# them).
ANCHORED = (3, 1, 5, 0)


def _wall_boxes(rng) -> list[Box]:
    def grey():
        g = float(np.clip(0.75 + rng.uniform(-0.05, 0.05), 0, 1))
        return (g, g, g * 0.97)

    outer = [
        Box("wall_west", XMIN - 2 * T, XMIN, YMIN - 2 * T, YMAX + 2 * T, HEIGHT, grey()),
        Box("wall_east", XMAX, XMAX + 2 * T, YMIN - 2 * T, YMAX + 2 * T, HEIGHT, grey()),
        Box("wall_south", XMIN, XMAX, YMIN - 2 * T, YMIN, HEIGHT, grey()),
        Box("wall_north", XMIN, XMAX, YMAX, YMAX + 2 * T, HEIGHT, grey()),
    ]
    inner = []
    for name, axis, c, a, b in INTERIOR:
        if axis == "x":
            inner.append(Box(name, c - T, c + T, a, b, HEIGHT, grey()))
        else:
            inner.append(Box(name, a, b, c - T, c + T, HEIGHT, grey()))
    return outer + inner


def _tone(rng, tone: str) -> tuple[float, float, float]:
    if tone == "dark":
        g = rng.uniform(0.05, 0.25)
    elif tone == "light":
        g = rng.uniform(0.70, 0.90)
    elif tone == "mid":
        g = rng.uniform(0.35, 0.55)
    else:  # plant: dark green
        return (0.08, float(rng.uniform(0.20, 0.30)), 0.08)
    tint = rng.uniform(-0.03, 0.03, size=3)
    return tuple(float(np.clip(g + t, 0, 1)) for t in tint)


def _furniture(rng) -> list[Box]:
    out = []
    for name, x0, x1, y0, y1, h, tone, jit in FURNITURE:
        dx, dy = rng.uniform(-jit, jit, size=2) if jit > 0 else (0.0, 0.0)
        z0 = 0.6 if name == "tv" else 0.0
        out.append(Box(name, x0 + dx, x1 + dx, y0 + dy, y1 + dy, h, _tone(rng, tone), zmin=z0))
    return out


def _panel(name, normal, c, a, b, z0, z1, rgb) -> Box:
    """A thin visual panel on a wall face at coordinate ``c`` facing ``normal``, spanning [a, b]."""
    d = 0.01 if normal[0] == "+" else -0.01
    lo, hi = sorted((c + 0.002 * np.sign(d), c + d))
    if normal[1] == "x":
        return Box(name, lo, hi, a, b, z1, rgb, zmin=z0)
    return Box(name, a, b, lo, hi, z1, rgb, zmin=z0)


def _windows(rng) -> list[Box]:
    faces = {"south": ("+y", YMIN), "north": ("-y", YMAX), "west": ("+x", XMIN),
             "east": ("-x", XMAX)}
    out = []
    for i, (wall, centre) in enumerate(WINDOWS):
        normal, c = faces[wall]
        m = centre + rng.uniform(-0.15, 0.15)
        w = float(rng.uniform(0.97, 1.0))
        out.append(_panel(f"window_{i}", normal, c, m - 0.55, m + 0.55, 0.9, 2.1, (w, w, w)))
    return out


def _pictures(rng, taken: list[Box], n: int = 10) -> list[Box]:
    """``n`` pictures; the first ``len(ANCHORED)`` go one each on the faces in ``ANCHORED``."""
    out = []
    tries = 0
    while len(out) < n and tries < 500:
        tries += 1
        i = ANCHORED[len(out)] if len(out) < len(ANCHORED) else rng.integers(len(PICTURE_FACES))
        normal, c, a, b = PICTURE_FACES[i]
        size = rng.uniform(0.4, 1.0)
        if b - a < size:
            continue
        m = rng.uniform(a + size / 2, b - size / 2)
        zc = rng.uniform(1.0, 1.7)
        g = 0.08 if rng.random() < 0.5 else 0.95
        p = _panel(f"picture_{len(out)}", normal, c, m - size / 2, m + size / 2,
                   zc - size / 2, zc + size / 2, (g, g, g))
        if any(_overlap3(p, q, 0.1) for q in taken + out):
            continue
        out.append(p)
    return out


def _overlap3(p: Box, q: Box, margin: float) -> bool:
    return (p.xmin < q.xmax + margin and q.xmin < p.xmax + margin and p.ymin < q.ymax + margin
            and q.ymin < p.ymax + margin and p.zmin < q.zmax + margin and q.zmin < p.zmax + margin)


def apartment(seed: int = 0) -> World:
    """Build the apartment's geometry for ``seed`` (deterministic)."""
    rng = np.random.default_rng(seed)
    obstacles = _wall_boxes(rng) + _furniture(rng)
    windows = _windows(rng)
    decor = windows + _pictures(rng, windows)
    rooms = {
        "living": (-2.03, XMAX, YMIN, 1.49), "kitchen": (-2.03, 0.44, 1.49, YMAX),
        "entryway": (0.54, XMAX, 1.59, YMAX), "bedroom": (XMIN, -2.13, -1.98, 1.49),
        "bathroom": (XMIN, -2.13, 1.59, YMAX), "study": (XMIN, -2.13, YMIN, -2.08),
    }
    return World("apartment", seed, (XMIN, XMAX, YMIN, YMAX), HEIGHT, obstacles, decor,
                 floor_rgb=(0.42, 0.37, 0.31), ceiling_rgb=CEILING, rooms=rooms)


def empty_room(seed: int = 0, half: float = 5.0) -> World:
    """A plain square room of side ``2·half`` with four grey walls (for drive tests)."""
    g = (0.7, 0.7, 0.7)
    h = half
    walls = [
        Box("wall_west", -h - 0.1, -h, -h - 0.1, h + 0.1, HEIGHT, g),
        Box("wall_east", h, h + 0.1, -h - 0.1, h + 0.1, HEIGHT, g),
        Box("wall_south", -h, h, -h - 0.1, -h, HEIGHT, g),
        Box("wall_north", -h, h, h, h + 0.1, HEIGHT, g),
    ]
    return World("empty", seed, (-h, h, -h, h), HEIGHT, walls, [], ceiling_rgb=CEILING)


#: Surface of each piece of furniture in the textured apartment (mbnav.sim.textures).
MATERIAL = {"counter": "wood", "fridge": "enamel", "kitchen_cabinet": "wood", "sofa": "fabric",
            "coffee_table": "wood", "tv_cabinet": "wood", "tv": "enamel", "dining_table": "wood",
            "chair_east": "wood", "chair_north": "wood", "chair_south": "wood", "desk": "wood",
            "desk_chair": "fabric", "shelf_west": "books", "shelf_east": "books",
            "shelf_south": "books", "floor_lamp": "fabric", "plant_entry": "foliage",
            "plant_corner": "foliage", "bed": "fabric", "wardrobe": "wood", "nightstand": "wood",
            "bathtub": "enamel", "sink_cabinet": "wood", "study_desk": "wood",
            "study_cabinet": "wood", "shoe_cabinet": "wood"}
#: Defaults of the textured apartment's knobs (conf/world/apartment_textured.yaml).
TEXTURE_CONTRAST, TEXEL_SIZE = 1.0, 0.02


def _material(b: Box) -> str:
    if b.name.startswith("wall_"):
        return "plaster"
    if b.name.startswith("window_"):
        return "window"
    if b.name.startswith("picture_"):
        return "photo"
    return MATERIAL[b.name]


def apartment_textured(seed: int = 0, texture_contrast: float = TEXTURE_CONTRAST,
                       texel_size: float = TEXEL_SIZE) -> World:
    """The apartment of ``seed`` with every surface textured (same layout and mean colours).

    Walls are plaster, the floor wooden boards, shelves full of books, pictures photographs
    (:mod:`mbnav.sim.textures`). ``texture_contrast`` scales every pattern (0: flat colours,
    drawn through the texture atlas); ``texel_size`` is the atlas' resolution in metres."""
    fence("world.texture_contrast", texture_contrast, "texture_contrast")
    fence("world.texel_size", texel_size, "texel_size")
    w = apartment(seed)
    w.name = "apartment_textured"
    w.obstacles = [replace(b, material=_material(b)) for b in w.obstacles]
    w.decor = [replace(b, material=_material(b)) for b in w.decor]
    w.texture = {"contrast": float(texture_contrast), "texel": float(texel_size)}
    return w


register_world("apartment", apartment)
register_world("apartment_textured", apartment_textured, ("texture_contrast", "texel_size"))
register_world("empty", empty_room)
