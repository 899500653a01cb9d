"""Surface textures of a world: material patterns, one texture atlas and one textured mesh.

A textured world is drawn as ONE visual mesh whose faces all read ONE texture atlas: every visible
face of every box gets its own rectangle of the atlas, at ``texel_size`` metres per texel, filled
with its material's pattern around the box's colour. The collision shapes stay plain boxes
(:mod:`mbnav.sim.build`). One body and one texture per client: TinyRenderer pays per body, and
PyBullet leaks memory when the same texture is loaded again and again.

Patterns (numpy only; each is zero-mean with unit standard deviation, in texel units):

* ``plaster`` (walls, ceiling): soft 1/f^1.3 noise;
* ``planks`` (floor): 0.14 m boards of 0.5-1.6 m along x, each with its own tone and wood grain,
  and dark joints;
* ``wood`` (dark furniture, tables): grain streaks along the longer horizontal side;
* ``fabric`` (sofa, bed, chairs): soft mottling and seams;
* ``books`` (shelves): spines of random width and tone on boards 0.33 m apart;
* ``enamel`` (fridge, bathtub, light furniture): nearly plain;
* ``foliage`` (plants): high-contrast leaves;
* ``photo`` (pictures): scikit-image's photographs (shipped inside its wheel; nothing is
  downloaded), in a dark or light frame;
* ``window``: a bright pane in a light frame. (A dark cross of mullions made the paper route
  fail on world seeds 0 and 1: perfect memory 4/10 and 0/10, robots missing the first right
  turn; without it 5/6 and 5/6. Shelves' books at relative contrast 0.6 instead of 0.3 did
  the same. Walls and ceiling are smooth paint, relative contrast 0.02: at 0.06 their soft
  blotches read as landmarks, and FlyHash at 32,000 KCs kept the first right turn in 14/20
  trials on world seed 0 against 19/20.)

A texel is ``c = rgb * (1 + contrast * amplitude * pattern)``, clipped to [0, 1]: reflectance
varies multiplicatively, so dark furniture keeps a small absolute contrast, as real dark wood
does. ``amplitude`` is the material's relative contrast (:data:`AMPLITUDE`) and ``contrast`` the
world's knob (``world.texture_contrast``; 0 gives each box its flat colour). Photos are blended
towards their mean by the same knob.

Aliasing, decided from the camera: a 48-pixel render over 90 degrees has 1.9 degrees per pixel, so
a pixel covers 3.3 cm of a surface 1 m away and 10 cm at 3 m. TinyRenderer samples textures at the
nearest texel, without filtering. The patterns therefore hold no period shorter than
:data:`MIN_PERIOD` texels (8 cm at the default 2 cm texel), except the joints, seams, spines and
frames, which are edges of real objects; the render is then area-averaged to 33x33
(``vision.interpolation="area"``). ``benchmarks/bench_image_stats.py`` measures the flicker this
leaves between two poses 1 cm apart.

The atlas and the mesh are cached on disk (:func:`load_or_build`), keyed by a hash of everything
that makes them: the world's boxes, colours, materials, seed, the knobs and :data:`VERSION`.
A manifest holds the SHA-256 of the atlas' pixels and of the mesh file; a cache file that does not
match its manifest is rebuilt, never used.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from mbnav.io import atomic_write_bytes, atomic_write_json, read_json

log = logging.getLogger(__name__)

#: Bump when a pattern or the atlas layout changes: cached atlases of other versions are ignored.
VERSION = 4
#: Shortest period of the noise in the patterns, in texels (see the module's note on aliasing).
MIN_PERIOD = 4.0
#: Relative contrast of each material at ``texture_contrast = 1``.
AMPLITUDE = {"plaster": 0.02, "ceiling": 0.02, "planks": 0.22, "wood": 0.25, "fabric": 0.2,
             "books": 0.3, "enamel": 0.04, "foliage": 0.6, "photo": 1.0, "window": 1.0,
             "flat": 0.0}
MATERIALS = tuple(sorted(AMPLITUDE))
#: Photographs inside scikit-image's wheel used for pictures (``skimage.data`` names).
PHOTOS = ("astronaut", "camera", "coffee", "chelsea", "rocket", "clock", "coins", "moon",
          "stereo_motorcycle", "hubble_deep_field", "immunohistochemistry", "brick")
ATLAS_WIDTH = 2048
PAD = 1  # texels of replicated border around each face's rectangle (nearest sampling at edges)


def cache_root() -> Path:
    """Folder of cached textures: ``$MBNAV_TEXTURE_CACHE``, else ``$XDG_CACHE_HOME/mbnav``."""
    env = os.environ.get("MBNAV_TEXTURE_CACHE")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or (Path.home() / ".cache")
    return Path(base).expanduser() / "mbnav" / "textures"


# ---- patterns ----
def _unit(a: np.ndarray) -> np.ndarray:
    a = a - a.mean()
    s = a.std()
    return a / s if s > 1e-12 else np.zeros_like(a)


def pink_noise(h: int, w: int, rng, beta: float = 1.0, min_period: float = MIN_PERIOD):
    """(h, w) noise with amplitude spectrum ∝ 1/f^beta, rolled off below ``min_period`` texels."""
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.rfftfreq(w)[None, :]
    f = np.hypot(fy, fx)
    f[0, 0] = 1.0
    amp = f ** -beta * np.exp(-((f * min_period) ** 4))
    amp[0, 0] = 0.0
    spec = amp * (rng.standard_normal(amp.shape) + 1j * rng.standard_normal(amp.shape))
    return _unit(np.fft.irfft2(spec, s=(h, w)))


def _streaks(h: int, w: int, rng, stretch: float = 12.0) -> np.ndarray:
    """Noise stretched ``stretch``-fold along u (columns): wood grain."""
    small = pink_noise(h, max(4, int(w / stretch)), rng, beta=1.0, min_period=2.0)
    return _unit(cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR))


def wood(h: int, w: int, rng, texel: float) -> np.ndarray:
    """Grain along u: streaks plus growth rings warped by soft noise."""
    v = np.arange(h)[:, None] * texel
    warp = pink_noise(h, w, rng, beta=1.8)
    rings = np.sin(2 * np.pi * (v / rng.uniform(0.05, 0.09) + 0.6 * warp))
    return _unit(0.7 * _streaks(h, w, rng) + 0.3 * rings)


def planks(h: int, w: int, rng, texel: float) -> np.ndarray:
    """Floor boards 0.14 m wide running along u, each of its own length and tone."""
    out = np.empty((h, w))
    board = max(2, int(round(0.14 / texel)))
    grain = _streaks(h, w, rng, stretch=20.0)
    for r0 in range(0, h, board):
        c = -int(rng.integers(0, int(1.6 / texel)))
        while c < w:
            length = int(rng.uniform(0.5, 1.6) / texel)
            tone = rng.normal(0.0, 1.0)
            a, b = max(c, 0), min(c + length, w)
            if b > a:
                out[r0:r0 + board, a:b] = tone + 0.6 * grain[r0:r0 + board, a:b]
                out[r0:r0 + board, a] = -3.0  # butt joint
            c += length
        out[r0, :] = -3.0  # long joint
    return _unit(out)


def fabric(h: int, w: int, rng, texel: float) -> np.ndarray:
    """Soft mottling with seams every 0.5-0.7 m along u."""
    out = pink_noise(h, w, rng, beta=1.5)
    step = max(3, int(rng.uniform(0.5, 0.7) / texel))
    out[:, step::step] -= 2.5
    return _unit(out)


def books(h: int, w: int, rng, texel: float) -> np.ndarray:
    """Book spines 2-7 cm wide of random tone and height on boards 0.33 m apart (v up)."""
    out = np.full((h, w), -1.5)
    shelf = max(4, int(round(0.33 / texel)))
    for r1 in range(h, 0, -shelf):  # rows count down from the top: fill from the bottom board
        r0 = max(0, r1 - shelf)
        c = 0
        while c < w:
            width = max(1, int(round(rng.uniform(0.02, 0.07) / texel)))
            if rng.random() < 0.12:  # a gap
                c += width
                continue
            top = r0 + int(rng.uniform(0.05, 0.4) * (r1 - r0))
            out[top:r1 - 1, c:c + width] = rng.normal(0.0, 1.0)
            c += width
        out[max(r1 - 1, 0), :] = -1.0  # the board
    return _unit(out)


def foliage(h: int, w: int, rng, texel: float) -> np.ndarray:
    """Leaves: thresholded noise, bright leaves on dark gaps."""
    n = pink_noise(h, w, rng, beta=0.8, min_period=3.0)
    return _unit(np.where(n > 0.2, 1.0, -1.0) + 0.3 * n)


PATTERNS = {"plaster": lambda h, w, rng, t: pink_noise(h, w, rng, beta=1.3),
            "ceiling": lambda h, w, rng, t: pink_noise(h, w, rng, beta=1.3),
            "enamel": lambda h, w, rng, t: pink_noise(h, w, rng, beta=1.6),
            "planks": planks, "wood": wood, "fabric": fabric, "books": books,
            "foliage": foliage}


def photo(name: str) -> np.ndarray:
    """A scikit-image photograph as float RGB in [0, 1] (grey photos repeated on 3 channels)."""
    try:
        import skimage.data
    except ImportError as err:  # pragma: no cover - a declared dependency
        raise ImportError("textured worlds need scikit-image (pip install scikit-image)") from err
    img = getattr(skimage.data, name)()
    if isinstance(img, tuple):  # stereo_motorcycle: (left, right, disparity)
        img = img[0]
    img = np.asarray(img, dtype=np.float64)
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    return img[:, :, :3] / 255.0


def picture(h: int, w: int, rng, texel: float, rgb, contrast: float) -> np.ndarray:
    """A framed photograph: mean tone near ``rgb``'s, a 3 cm frame of ``rgb``."""
    img = photo(PHOTOS[int(rng.integers(len(PHOTOS)))])
    ih, iw = img.shape[:2]
    aspect = w / h
    if iw / ih > aspect:  # crop to the panel's aspect
        cw = int(ih * aspect)
        x0 = int(rng.integers(0, iw - cw + 1))
        img = img[:, x0:x0 + cw]
    else:
        ch = int(iw / aspect)
        y0 = int(rng.integers(0, ih - ch + 1))
        img = img[y0:y0 + ch]
    img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
    g = float(np.mean(rgb))
    target = 0.25 if g < 0.5 else 0.8
    lum = img.mean(axis=2, keepdims=True)
    img = target + (img - lum.mean()) * min(1.0, 0.2 / max(lum.std(), 1e-6))
    out = np.clip(target + contrast * (img - target), 0.0, 1.0)
    f = max(1, int(round(0.03 / texel)))
    out[:f], out[-f:], out[:, :f], out[:, -f:] = rgb, rgb, rgb, rgb
    return out


def window(h: int, w: int, rng, texel: float, rgb, contrast: float) -> np.ndarray:
    """A bright pane (a faint vertical gradient of sky) in a light 4 cm frame."""
    g = float(np.mean(rgb))
    sky = g - 0.06 * contrast * np.linspace(0.0, 1.0, h)[:, None, None]
    out = np.broadcast_to(sky, (h, w, 3)).copy()
    frame = g - (g - 0.75) * min(contrast, 1.0)  # at contrast 0 the frame is the pane's tone
    f = max(1, int(round(0.04 / texel)))
    for sl in (np.s_[:f], np.s_[-f:], np.s_[:, :f], np.s_[:, -f:]):
        out[sl] = frame
    return np.clip(out, 0.0, 1.0)


def face_texels(material: str, h: int, w: int, rng, texel: float, rgb, contrast: float):
    """(h, w, 3) float RGB texels of one face of ``material`` around colour ``rgb``."""
    rgb = np.asarray(rgb, dtype=np.float64)
    if material == "photo":
        return picture(h, w, rng, texel, rgb, contrast)
    if material == "window":
        return window(h, w, rng, texel, rgb, contrast)
    amp = AMPLITUDE[material] * contrast
    if material == "flat" or amp == 0.0:
        return np.broadcast_to(rgb, (h, w, 3)).copy()
    pat = PATTERNS[material](h, w, rng, texel)
    return np.clip(rgb[None, None, :] * (1.0 + amp * pat[:, :, None]), 0.0, 1.0)


# ---- faces of boxes ----
@dataclass(frozen=True)
class Face:
    """One rectangle of a box: ``corners`` (4 xyz, counter-clockwise seen from outside), ``normal``.

    ``corners[0]`` is the texture's bottom-left, ``corners[1]`` its bottom-right (u), and
    ``corners[3]`` its top-left (v)."""

    box: str
    material: str
    rgb: tuple[float, float, float]
    corners: tuple
    normal: tuple[float, float, float]
    size: tuple[float, float]  # (u, v) in metres


def box_faces(box, *, top=True, bottom=False) -> list[Face]:
    """The faces of ``box``: its sides, and its ``top`` and ``bottom`` when asked.

    Side faces run u along the horizontal edge and v up. For the top and bottom, u runs along
    the longer horizontal edge (so wood grain and floor boards follow it)."""
    x0, x1, y0, y1, z0, z1 = box.xmin, box.xmax, box.ymin, box.ymax, box.zmin, box.zmax
    mat = box.material
    out = []

    def add(corners, normal):
        c = [np.asarray(p, dtype=np.float64) for p in corners]
        su = float(np.linalg.norm(c[1] - c[0]))
        sv = float(np.linalg.norm(c[3] - c[0]))
        out.append(Face(box.name, mat, tuple(box.rgb), tuple(tuple(p) for p in c),
                        tuple(float(n) for n in normal), (su, sv)))

    add([(x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1)], (1, 0, 0))
    add([(x0, y1, z0), (x0, y0, z0), (x0, y0, z1), (x0, y1, z1)], (-1, 0, 0))
    add([(x1, y1, z0), (x0, y1, z0), (x0, y1, z1), (x1, y1, z1)], (0, 1, 0))
    add([(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)], (0, -1, 0))
    along_x = (x1 - x0) >= (y1 - y0)
    if top:
        add([(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)] if along_x else
            [(x1, y0, z1), (x1, y1, z1), (x0, y1, z1), (x0, y0, z1)], (0, 0, 1))
    if bottom:
        add([(x0, y1, z0), (x1, y1, z0), (x1, y0, z0), (x0, y0, z0)] if along_x else
            [(x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0)], (0, 0, -1))
    return out


# ---- atlas and mesh ----
def _pack(sizes: list[tuple[int, int]], width: int) -> tuple[list[tuple[int, int]], int]:
    """Shelf packing of (h, w) rectangles, tallest first; returns origins (row, col) and height."""
    order = sorted(range(len(sizes)), key=lambda i: (-sizes[i][0], -sizes[i][1]))
    pos = [(0, 0)] * len(sizes)
    row = col = shelf_h = 0
    for i in order:
        h, w = sizes[i]
        if w > width:
            raise ValueError(f"texel_size is too small: a face needs {w} texels, more than the "
                             f"atlas width {width}; must be larger")
        if col + w > width:
            row, col, shelf_h = row + shelf_h, 0, 0
        pos[i] = (row, col)
        col += w
        shelf_h = max(shelf_h, h)
    return pos, row + shelf_h


def atlas_and_mesh(faces: list[Face], seed: int, texel: float, contrast: float):
    """Texture atlas ((H, W, 3) uint8, row 0 on top) and the OBJ text of all ``faces``.

    Faces are written to the mesh in the listed order (TinyRenderer draws in that order)."""
    rng = np.random.default_rng(seed)
    sizes = [(max(1, int(np.ceil(f.size[1] / texel))) + 2 * PAD,
              max(1, int(np.ceil(f.size[0] / texel))) + 2 * PAD) for f in faces]
    pos, height = _pack(sizes, ATLAS_WIDTH)
    atlas = np.zeros((height, ATLAS_WIDTH, 3), dtype=np.float64)
    for f, (h, w), (r, c) in zip(faces, sizes, pos, strict=True):
        tex = face_texels(f.material, h - 2 * PAD, w - 2 * PAD, rng, texel, f.rgb, contrast)
        tex = tex[::-1]  # texel rows count up the face (v); atlas rows count down the image
        atlas[r:r + h, c:c + w] = np.pad(tex, ((PAD, PAD), (PAD, PAD), (0, 0)), mode="edge")
    img = np.round(atlas * 255.0).astype(np.uint8)
    lines = ["# mbnav textured world: one quad (two triangles) per face"]
    vts, fs = [], []
    for k, (f, (h, w), (r, c)) in enumerate(zip(faces, sizes, pos, strict=True)):
        for q in f.corners:
            lines.append("v {:.5f} {:.5f} {:.5f}".format(*q))
        lines.append("vn {:.1f} {:.1f} {:.1f}".format(*f.normal))
        # (u, v) of the rectangle's inner corners; v = 0 at the atlas' bottom row
        u0, u1 = (c + PAD) / ATLAS_WIDTH, (c + w - PAD) / ATLAS_WIDTH
        v1, v0 = 1 - (r + PAD) / height, 1 - (r + h - PAD) / height
        vts += [f"vt {u0:.7f} {v0:.7f}", f"vt {u1:.7f} {v0:.7f}", f"vt {u1:.7f} {v1:.7f}",
                f"vt {u0:.7f} {v1:.7f}"]
        i, n = 4 * k, k + 1
        fs.append(f"f {i + 1}/{i + 1}/{n} {i + 2}/{i + 2}/{n} {i + 3}/{i + 3}/{n}")
        fs.append(f"f {i + 1}/{i + 1}/{n} {i + 3}/{i + 3}/{n} {i + 4}/{i + 4}/{n}")
    obj = "\n".join(lines + vts + fs) + "\n"
    return img, obj


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def spec_key(faces: list[Face], seed: int, texel: float, contrast: float) -> str:
    """Hash of everything that makes the atlas and mesh (the cache file's name)."""
    spec = {"version": VERSION, "seed": int(seed), "texel": float(texel),
            "contrast": float(contrast), "width": ATLAS_WIDTH, "pad": PAD,
            "min_period": MIN_PERIOD, "amplitude": AMPLITUDE, "photos": PHOTOS,
            "faces": [[f.box, f.material, list(f.rgb), [list(p) for p in f.corners]]
                      for f in faces]}
    return _digest(json.dumps(spec, sort_keys=True).encode())[:20]


def _read_valid(png: Path, obj: Path, manifest: Path) -> bool:
    try:
        m = read_json(manifest)
        img = cv2.imread(str(png), cv2.IMREAD_UNCHANGED)
        if img is None:
            return False
        ok = (_digest(np.ascontiguousarray(img).tobytes()) == m["atlas_sha256"]
              and _digest(obj.read_bytes()) == m["mesh_sha256"])
        return bool(ok)
    except (OSError, ValueError, KeyError, TypeError):
        return False


def load_or_build(faces: list[Face], seed: int, texel: float, contrast: float,
                  folder: str | os.PathLike | None = None) -> tuple[Path, Path]:
    """Paths of the cached atlas (PNG) and mesh (OBJ), built and written when absent or corrupt."""
    folder = Path(folder) if folder is not None else cache_root()
    key = spec_key(faces, seed, texel, contrast)
    png, obj = folder / f"atlas_{key}.png", folder / f"atlas_{key}.obj"
    manifest = folder / f"atlas_{key}.json"
    if manifest.exists() or png.exists() or obj.exists():
        if _read_valid(png, obj, manifest):
            return png, obj
        log.warning("texture cache %s does not match its manifest; rebuilding it", png)
    img, text = atlas_and_mesh(faces, seed, texel, contrast)
    folder.mkdir(parents=True, exist_ok=True)
    bgr = np.ascontiguousarray(img[:, :, ::-1])
    ok, buf = cv2.imencode(".png", bgr)
    if not ok:  # pragma: no cover - OpenCV always encodes a uint8 image
        raise OSError(f"could not encode the texture atlas {png}")
    atomic_write_bytes(png, buf.tobytes())
    atomic_write_bytes(obj, text.encode())
    atomic_write_json(manifest, {"atlas_sha256": _digest(bgr.tobytes()),
                                 "mesh_sha256": _digest(text.encode()), "key": key})
    return png, obj


# ---- outdoor materials (world=tussocks, mbnav.sim.tussocks) ----
# Registered into PATTERNS and AMPLITUDE; like the others, each pattern is zero-mean with unit
# standard deviation and holds no noise period shorter than MIN_PERIOD texels.
def grass(h: int, w: int, rng, texel: float) -> np.ndarray:
    """Ground of sparse grass and bare soil: soft 1/f^1.2 mottling plus darker patches of
    0.5-2 m (1/f^2 noise, thresholded softly)."""
    fine = pink_noise(h, w, rng, beta=1.2)
    patches = pink_noise(h, w, rng, beta=2.0)
    return _unit(0.6 * fine + 0.8 * np.tanh(2.0 * patches))


def meadow(h: int, w: int, rng, texel: float) -> np.ndarray:
    """Ground of grass and bare soil with large light and dark patches: :func:`grass`'s soft
    mottling under 1/f noise of periods from 1 m up, thresholded softly into patches of about
    1-3 m, whose tone carries the most of the variance. Nearby ground then changes visibly
    within a step of the robot, as the field's distant skyline does not."""
    fine = pink_noise(h, w, rng, beta=1.2)
    patches = pink_noise(h, w, rng, beta=1.0, min_period=max(MIN_PERIOD, 1.0 / texel))
    return _unit(0.4 * fine + np.tanh(1.5 * patches))


def tussock(h: int, w: int, rng, texel: float) -> np.ndarray:
    """A grass clump: blades as vertical streaks (noise stretched 8-fold along v), darker at the
    base (v = 0) than at the tips."""
    small = pink_noise(max(4, int(h / 8)), w, rng, beta=1.0, min_period=2.0)
    blades = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    base = np.linspace(-1.0, 1.0, h)[:, None] if h > 1 else np.zeros((1, 1))
    return _unit(blades + 0.5 * base)


def treeline(h: int, w: int, rng, texel: float) -> np.ndarray:
    """A distant skyline painted on a panel (row 0 = the panel's bottom): dark tree crowns over
    low hills, reaching 45-100 % of the face's height, and bright sky in the notches between
    them. The crowns reach the panel's top edge often, so that edge reads as treetops against
    the renderer's sky rather than as a line.

    Crowns are half-ellipses 0.8-3 m wide (at least 2·MIN_PERIOD texels), so the outline holds
    no period shorter than the render can resolve; the tree mass has soft mottling."""
    u = np.arange(w) * texel
    top = np.full(w, 0.45 * h)  # rows
    hill = pink_noise(1, w, rng, beta=2.0)[0]
    top += 0.12 * h * (hill - hill.min()) / max(np.ptp(hill), 1e-9)
    for _ in range(max(1, int(w * texel / 0.7))):
        c = rng.uniform(0.0, w * texel)
        half = max(rng.uniform(0.4, 1.5), MIN_PERIOD * texel)
        peak = rng.uniform(0.6, 1.15) * h
        inside = np.abs(u - c) < half
        crown = peak * np.sqrt(np.clip(1.0 - ((u - c) / half) ** 2, 0.0, 1.0))
        top = np.where(inside, np.maximum(top, crown), top)
    top = np.minimum(top, 0.97 * h)  # a row of sky under the top edge at the highest crowns
    rows = np.arange(h)[:, None]
    mass = 0.05 * pink_noise(h, w, rng, beta=1.5)
    return _unit(np.where(rows < top[None, :], -1.0 + mass, 1.0))


def groves(h: int, w: int, rng, texel: float) -> np.ndarray:
    """A distant skyline of groves painted on a tall panel (row 0 = the panel's bottom): low
    dark hills (15-27 % of the face's height) carrying scattered single trees (up to 30-50 %),
    and groves 3-9 m wide, each a run of crowns of one tone of its own (near black to mid
    grey), reaching 55-100 % of the height; bright sky in the gaps between the groves.

    Unlike :func:`treeline`, whose crowns (0.8-3 m) are narrower than the robot's 7x7 blur
    (about 19 degrees) at 13-25 m, the silhouette's height and tone vary at the scale of the
    groves, 7-35 degrees of azimuth, so the blurred views still differ from heading to heading.
    Every crown is at least 2·MIN_PERIOD texels wide."""
    u = np.arange(w) * texel
    hill = pink_noise(1, w, rng, beta=2.0)[0]
    top = (0.15 + 0.12 * (hill - hill.min()) / max(np.ptp(hill), 1e-9)) * h  # rows
    tone = np.full(w, -1.0)          # column tone of the hill and its single trees
    for _ in range(max(1, int(w * texel / 2.0))):  # scattered single trees on the hills
        c = rng.uniform(0.0, w * texel)
        half = max(rng.uniform(0.4, 1.0), MIN_PERIOD * texel)
        crown = rng.uniform(0.3, 0.5) * h * np.sqrt(np.clip(1 - ((u - c) / half) ** 2, 0, 1))
        top = np.maximum(top, crown)
    for _ in range(max(1, int(round(w * texel / 8.0)))):  # groves
        c, half = rng.uniform(0.0, w * texel), rng.uniform(1.5, 4.5)
        peak, shade = rng.uniform(0.55, 1.0) * h, rng.uniform(-1.0, -0.35)
        g = np.zeros(w)
        for x in np.linspace(c - half, c + half, max(2, int(2 * half / 0.9))):
            r = max(rng.uniform(0.6, 1.3), MIN_PERIOD * texel)
            env = math.sqrt(max(0.0, 1.0 - ((x - c) / (half + r)) ** 2))  # rounded outline
            hgt = peak * rng.uniform(0.85, 1.0) * env
            g = np.maximum(g, hgt * np.sqrt(np.clip(1 - ((u - x) / r) ** 2, 0, 1)))
        mine = g > top
        tone = np.where(mine, shade, tone)
        top = np.maximum(top, g)
    top = np.minimum(top, 0.97 * h)
    rows = np.arange(h)[:, None]
    mass = 0.05 * pink_noise(h, w, rng, beta=1.5)
    return _unit(np.where(rows < top[None, :], tone[None, :] + mass, 1.0))


PATTERNS.update(grass=grass, meadow=meadow, tussock=tussock, treeline=treeline, groves=groves,
                bush=lambda h, w, rng, t: foliage(h, w, rng, t))
AMPLITUDE.update(grass=0.3, meadow=0.45, tussock=0.35, bush=0.45, treeline=1.2, groves=1.2)
MATERIALS = tuple(sorted(AMPLITUDE))
