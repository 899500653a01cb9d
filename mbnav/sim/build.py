"""Turn a :class:`~mbnav.sim.world.World` into PyBullet bodies in one client.

Obstacles get a box collision shape and a coloured box visual; decor panels are visual-only;
the floor is a thin slab (the only body a wheel may touch without it counting as a collision) and
the ceiling a slab just above the walls. A world with ``texture`` set is drawn instead as one
textured mesh over collision-only boxes (:func:`build_textured`, :mod:`mbnav.sim.textures`).

Every static body is a rigid body in maximal coordinates (``useMaximalCoordinates``), not a
fixed-base multibody, which is PyBullet's default for ``createMultiBody``. Bullet steps every
multibody's kinematics and bounding boxes each physics step, even with a fixed base and no links,
so the static world cost about two-fifths of a control period's physics. The poses of the robot,
its contacts (with the floor and with furniture it hits) and the images are the same to the last
bit either way (tests/sim/test_sim_world.py; ``benchmarks/bench_physics.py`` times both).

Creation order is draw order. TinyRenderer draws bodies in the order they were created and runs
its (costly) fragment shader on every pixel that passes the depth test at that moment, so a big
wall drawn before the sofa in front of it is shaded twice where they overlap. Bodies are
therefore created small first (by their largest face), then the ceiling, then the floor: the
depth test then rejects most hidden pixels of the big room shell before they are shaded. The
image does not depend on the order (benchmarks/bench_step.py and tests/sim/test_sim_world.py
check it pixel for pixel); the render is about 1.2× faster.

A textured world's mesh leaves out the faces that no camera can see (:func:`hidden_faces`):
faces that face away from every eye inside the world's bounds (the outer sides of the outer
walls, tops above :data:`EYE_TOP`), and faces that lie inside another box, whose own faces
hide them from every eye outside it. The other faces keep their order, vertices and texture
coordinates to the last digit, so the image is the same pixel for pixel
(tests/sim/test_render_identity.py); ``cull=False`` (or :data:`CULL`) builds the whole mesh.
TinyRenderer rejects a back face after transforming its three vertices, so what culling saves
is that per-triangle work: about a fifth of the tussock field's triangles and an eighth of
the apartment's (``benchmarks/bench_render.py`` times it and counts where a render's time goes).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pybullet as p

from mbnav.io import atomic_write_bytes
from mbnav.sim import textures
from mbnav.sim.world import Box, World

#: Build static bodies as rigid bodies (True) or as fixed-base multibodies (False: the same
#: trajectories and images, slower physics; kept to test and time that).
RIGID_STATIC = True
#: Leave the faces no camera can see out of a textured world's mesh (:func:`hidden_faces`);
#: False builds the whole mesh, as before (the same image; kept to test and time that).
CULL = True
#: Highest eye (m above the floor) for which the culled mesh is exact: a top face at or above it
#: is left out. Far above any camera height the config allows, its test-time offsets included.
EYE_TOP = 10.0
#: Tolerance (m) of the geometric tests in :func:`hidden_faces`.
_EPS = 1e-9


def _static_body(client: int, **kwargs) -> int:
    """``createMultiBody`` of a massless (static) body, as set by RIGID_STATIC."""
    return p.createMultiBody(baseMass=0, useMaximalCoordinates=RIGID_STATIC,
                             physicsClientId=client, **kwargs)


def _body(client: int, box: Box, collide: bool) -> int:
    he = box.half_extents
    rgba = [*box.rgb, 1.0]
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=rgba, physicsClientId=client)
    col = (p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=client)
           if collide else -1)
    return _static_body(client, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
                        basePosition=box.center)


def _largest_face(box: Box) -> float:
    hx, hy, hz = box.half_extents
    return max(hx * hy, hx * hz, hy * hz)


def _shell(world: World) -> tuple[Box, Box | None]:
    """The floor slab and the ceiling slab (None for a world without a ceiling)."""
    xmin, xmax, ymin, ymax = world.bounds
    m = 0.5
    floor = Box("floor", xmin - m, xmax + m, ymin - m, ymax + m, 0.0, world.floor_rgb, zmin=-0.1,
                material=world.floor_material)
    ceil = (Box("ceiling", xmin - m, xmax + m, ymin - m, ymax + m, world.height + 0.1,
                world.ceiling_rgb, zmin=world.height, material=world.ceiling_material)
            if world.ceiling_rgb is not None else None)
    return floor, ceil


def _floor_friction(client: int, floor_id: int) -> None:
    p.changeDynamics(floor_id, -1, lateralFriction=1.0, spinningFriction=0.0, rollingFriction=0.0,
                     physicsClientId=client)


def build(client: int, world: World, small_first: bool = True,
          texture_dir=None, cull: bool | None = None) -> tuple[int, dict[int, str]]:
    """Create the world's bodies; return (floor body id, {body id: name} of collidable bodies).

    ``small_first=False`` creates them as listed (floor, ceiling, obstacles, decor): the same
    image, rendered more slowly; kept to test that the order changes nothing but the time.
    A textured world goes to :func:`build_textured` (``texture_dir``: its cache folder; ``cull``:
    leave out its hidden faces, default :data:`CULL`)."""
    if world.texture is not None:
        return build_textured(client, world, texture_dir, cull)
    floor, ceil = _shell(world)
    items = [(b, True) for b in world.obstacles] + [(b, False) for b in world.decor]
    shell = [(floor, True)] + ([(ceil, False)] if ceil is not None else [])
    if small_first:  # stable sort: boxes with equal faces keep the listed order
        order = sorted(items, key=lambda item: _largest_face(item[0])) + shell[::-1]
    else:
        order = shell + items
    names, floor_id = {}, None
    for b, collide in order:
        uid = _body(client, b, collide)
        if b is floor:
            floor_id = uid
        elif collide:
            names[uid] = b.name
    _floor_friction(client, floor_id)
    return floor_id, names


def world_faces(world: World) -> list:
    """Every visible face of a world, in draw order: small faces first, then ceiling, then floor.

    Obstacles and decor show their sides and top (and their bottom when they hang above the
    floor); the floor shows its top and the ceiling its underside."""
    floor, ceil = _shell(world)
    faces = []
    for b in world.obstacles + world.decor:
        faces += textures.box_faces(b, bottom=b.zmin > 1e-6)
    faces.sort(key=lambda f: f.size[0] * f.size[1])  # stable: equal faces keep the listed order
    if ceil is not None:
        faces += [f for f in textures.box_faces(ceil, top=False, bottom=True)
                  if f.normal == (0.0, 0.0, -1.0)]
    faces += [f for f in textures.box_faces(floor) if f.normal == (0.0, 0.0, 1.0)]
    return faces


def _never_front(face, bounds, eye_top: float) -> bool:
    """True when ``face`` faces away from every eye (x, y) inside ``bounds`` at heights in
    (0, ``eye_top``]. TinyRenderer culls a triangle when the eye lies on its plane or behind it."""
    xmin, xmax, ymin, ymax = bounds
    n = face.normal
    axis = int(np.argmax(np.abs(n)))
    plane = face.corners[0][axis]
    low, high = ((xmin, xmax), (ymin, ymax), (0.0, eye_top))[axis]
    return plane >= high if n[axis] > 0 else plane <= low


def _inside_any(face, names: list[str], lo: np.ndarray, hi: np.ndarray) -> bool:
    """True when ``face`` lies in a closed box (``lo``, ``hi``: (B, 3) corners of the boxes
    named ``names``) other than its own, and not on that box's surface facing the same way
    (where it would show, as a decal does). The box's faces then hide it from every eye outside
    the box."""
    c = np.asarray(face.corners)
    flo, fhi = c.min(axis=0), c.max(axis=0)
    n = face.normal
    axis = int(np.argmax(np.abs(n)))
    outward = hi[:, axis] if n[axis] > 0 else lo[:, axis]
    ok = ((flo >= lo - _EPS).all(axis=1) & (fhi <= hi + _EPS).all(axis=1)
          & (np.abs(c[0, axis] - outward) > _EPS))
    return any(names[i] != face.box for i in np.flatnonzero(ok))


def hidden_faces(world: World, faces: list | None = None, eye_top: float = EYE_TOP) -> list[bool]:
    """For each face of ``faces`` (default :func:`world_faces`), whether no camera can see it.

    A face is hidden when it faces away from every eye inside ``world.bounds`` between the floor
    and ``eye_top`` (the outer sides and ends of the outer walls, the far sides of the tussock
    field's skyline, tops above ``eye_top``), or when it lies inside another obstacle or decor
    box (a lobe of a tussock inside its core, a wall's end inside the wall it meets). Exact for
    every eye inside the bounds, above the floor, at most ``eye_top`` high and outside every box,
    which every free pose of the robot is."""
    faces = world_faces(world) if faces is None else faces
    boxes = world.obstacles + world.decor
    names = [b.name for b in boxes]
    lo = np.array([[b.xmin, b.ymin, b.zmin] for b in boxes]).reshape(-1, 3)
    hi = np.array([[b.xmax, b.ymax, b.zmax] for b in boxes]).reshape(-1, 3)
    out = []
    for f in faces:
        if f.box in ("floor", "ceiling"):
            out.append(False)
            continue
        out.append(_never_front(f, world.bounds, eye_top) or _inside_any(f, names, lo, hi))
    return out


def mesh_subset(obj_text: str, keep) -> str:
    """The OBJ text of the quads ``keep`` (indices into the faces of ``obj_text``, as written by
    :func:`mbnav.sim.textures.atlas_and_mesh`: four ``v``, one ``vn`` and four ``vt`` per face,
    two triangles each), in that order. Vertex, normal and texture-coordinate lines are copied
    verbatim, so every kept triangle has the same numbers as in the whole mesh."""
    v, vn, vt, nf = [], [], [], 0
    for line in obj_text.splitlines():
        if line.startswith("v "):
            v.append(line)
        elif line.startswith("vn "):
            vn.append(line)
        elif line.startswith("vt "):
            vt.append(line)
        elif line.startswith("f "):
            nf += 1
    if not (len(v) == len(vt) == 4 * len(vn) and nf == 2 * len(vn)):
        raise ValueError(f"mesh has {len(v)} v, {len(vt)} vt, {len(vn)} vn and {nf} f lines; "
                         "must have four v and vt, one vn and two f lines per face")
    out_v, out_vn, out_vt, out_f = [], [], [], []
    for j, k in enumerate(keep):
        out_v += v[4 * k:4 * k + 4]
        out_vt += vt[4 * k:4 * k + 4]
        out_vn.append(vn[k])
        i, n = 4 * j, j + 1
        out_f.append(f"f {i + 1}/{i + 1}/{n} {i + 2}/{i + 2}/{n} {i + 3}/{i + 3}/{n}")
        out_f.append(f"f {i + 1}/{i + 1}/{n} {i + 3}/{i + 3}/{n} {i + 4}/{i + 4}/{n}")
    head = [f"# mbnav textured world: {len(out_vn)} of {len(vn)} faces (the others hidden)"]
    return "\n".join(head + out_v + out_vn + out_vt + out_f) + "\n"


def culled_mesh(world: World, obj: Path, faces: list | None = None) -> Path:
    """The mesh file ``obj`` (the whole world's) without its hidden faces (:func:`hidden_faces`),
    written atomically beside it under a name made of its content's hash."""
    faces = world_faces(world) if faces is None else faces
    keep = [k for k, hidden in enumerate(hidden_faces(world, faces)) if not hidden]
    text = mesh_subset(Path(obj).read_text(), keep).encode()
    digest = hashlib.sha256(text).hexdigest()[:12]
    path = Path(obj).with_name(f"{Path(obj).stem}_culled_{digest}.obj")
    try:
        same = path.read_bytes() == text
    except OSError:
        same = False
    if not same:
        atomic_write_bytes(path, text)
    return path


def _hide(client: int, uid: int) -> None:
    """Make a collision-only body invisible: without a visual shape PyBullet draws its collision
    shape in white, and a transparent one is skipped by the renderer."""
    p.changeVisualShape(uid, -1, rgbaColor=[1, 1, 1, 0], physicsClientId=client)


#: A textured world with more obstacles than this gets their collision boxes grouped into static
#: compound bodies, one per TILE x TILE metres of floor: Bullet updates every body's bounding box
#: every physics step, about 8 us per body per control period, so 800 separate boxes cost 6 ms.
COMPOUND_ABOVE = 100
TILE = 2.0  # m


def _tiles(boxes: list[Box]) -> list[list[Box]]:
    """``boxes`` grouped by the TILE x TILE floor cell holding their centre (deterministic)."""
    groups: dict[tuple[int, int], list[Box]] = {}
    for b in boxes:
        cx, cy, _ = b.center
        groups.setdefault((int(cx // TILE), int(cy // TILE)), []).append(b)
    return [groups[k] for k in sorted(groups)]


def _collision_body(client: int, boxes: list[Box]) -> int:
    """One static, hidden body whose collision shape is ``boxes`` (one box or a compound)."""
    if len(boxes) == 1:
        b = boxes[0]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=b.half_extents,
                                     physicsClientId=client)
        uid = _static_body(client, baseCollisionShapeIndex=col, basePosition=b.center)
    else:
        col = p.createCollisionShapeArray([p.GEOM_BOX] * len(boxes),
                                          halfExtents=[b.half_extents for b in boxes],
                                          collisionFramePositions=[b.center for b in boxes],
                                          physicsClientId=client)
        uid = _static_body(client, baseCollisionShapeIndex=col, basePosition=[0, 0, 0])
    _hide(client, uid)
    return uid


def touched(boxes, point) -> str:
    """Name of the box of a compound body nearest a contact ``point`` (x, y, z) on it."""
    x, y, z = point

    def gap(b: Box) -> float:
        dz = max(b.zmin - z, 0.0, z - b.zmax)
        return float(np.hypot(b.distance(x, y), dz))

    return min(boxes, key=gap).name


def build_textured(client: int, world: World, texture_dir=None,
                   cull: bool | None = None) -> tuple[int, dict]:
    """Collision-only boxes plus one visual mesh with one texture atlas (cached on disk).

    The atlas and its mesh are made from every face (:func:`world_faces`); with ``cull``
    (default :data:`CULL`) the mesh drawn leaves out the hidden ones (:func:`culled_mesh`).

    The names map body ids to box names; above COMPOUND_ABOVE obstacles a body is a compound of
    the boxes of one floor tile, and its value is that tuple of boxes (:func:`touched` names the
    one a contact is on)."""
    floor, _ = _shell(world)
    names = {}
    if len(world.obstacles) > COMPOUND_ABOVE:
        for group in _tiles(world.obstacles):
            names[_collision_body(client, group)] = tuple(group)
    else:
        for b in world.obstacles:
            names[_collision_body(client, [b])] = b.name
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=floor.half_extents,
                                 physicsClientId=client)
    floor_id = _static_body(client, baseCollisionShapeIndex=col, basePosition=floor.center)
    _hide(client, floor_id)
    _floor_friction(client, floor_id)
    faces = world_faces(world)
    png, obj = textures.load_or_build(faces, world.seed, world.texture["texel"],
                                      world.texture["contrast"], texture_dir)
    if CULL if cull is None else cull:
        obj = culled_mesh(world, obj, faces)
    vis = p.createVisualShape(p.GEOM_MESH, fileName=str(obj), rgbaColor=[1, 1, 1, 1],
                              physicsClientId=client)
    body = _static_body(client, baseVisualShapeIndex=vis)
    tex = p.loadTexture(str(png), physicsClientId=client)
    p.changeVisualShape(body, -1, textureUniqueId=tex, physicsClientId=client)
    return floor_id, names
