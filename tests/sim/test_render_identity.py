"""The culled mesh of a textured world (mbnav.sim.build.hidden_faces) draws the same pixels as
the whole mesh, and leaves the collision geometry as it was."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

import mbnav.sim.build as build
from mbnav.nav.pursuit import replay
from mbnav.nav.routes import resolve_route
from mbnav.sim import Simulation, make_world
from mbnav.sim.world import Box, World

ROUTES = {"apartment_textured": "paper", "tussocks": "tussock_east"}


def _pair(world: str, monkeypatch) -> dict[str, Simulation]:
    sims = {}
    for name, cull in (("old", False), ("new", True)):
        monkeypatch.setattr(build, "CULL", cull)
        sims[name] = Simulation(0, world=world)
    return sims


def _random_poses(world, n: int, seed: int) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = world.bounds
    out = []
    while len(out) < n:
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if world.is_free(x, y, 0.28):
            out.append((x, y, rng.uniform(-math.pi, math.pi)))
    return out


def _route_poses(world: str, step: float) -> list:
    route = resolve_route(ROUTES[world], make_world(world, 0))
    return [tuple(q) for q in replay(route.start, route.commands, step=step)]


def _bodies(sim: Simulation) -> list:
    """Every body's collision shapes (type, dimensions, frames) and its mass, in id order."""
    out = []
    for uid in range(p.getNumBodies(physicsClientId=sim.client)):
        try:
            shapes = p.getCollisionShapeData(uid, -1, physicsClientId=sim.client)
        except p.error:  # the visual mesh has no collision shape
            shapes = []
        out.append((p.getBodyInfo(uid, physicsClientId=sim.client),
                    p.getDynamicsInfo(uid, -1, physicsClientId=sim.client)[:2],
                    p.getBasePositionAndOrientation(uid, physicsClientId=sim.client),
                    [s[2:] for s in shapes],
                    len(p.getVisualShapeData(uid, physicsClientId=sim.client))))
    return out


def _drive(sim: Simulation) -> tuple[list[str], np.ndarray]:
    """Wavy drives from three random starts: the names touched and the poses."""
    rng = np.random.default_rng(7)
    hits, poses = [], []
    for x, y, th in _random_poses(sim.world, 3, seed=7):
        sim.reset(x, y, th)
        for omega in rng.normal(0.0, 0.6, 60):
            hits += sim.step(0.6, omega)
            poses.append(sim.pose())
    return hits, np.array(poses)


def _assert_same(sims, poses) -> None:
    old = np.stack([sims["old"].render_at(*q) for q in poses])
    new = np.stack([sims["new"].render_at(*q) for q in poses])
    assert old.std() > 10  # real views, not blank frames
    np.testing.assert_array_equal(new, old)


@pytest.mark.parametrize("world", sorted(ROUTES))
def test_culled_mesh_same_pixels_same_collisions(world, monkeypatch):
    """A few route and random poses render bit for bit the same; the culled mesh really has
    fewer faces; every body's collision shapes, mass and pose, and the names, are the same; a
    drive into the clutter touches the same bodies at the same poses."""
    sims = _pair(world, monkeypatch)
    try:
        w = sims["new"].world
        hidden = build.hidden_faces(w)
        assert 0 < sum(hidden) < len(hidden)
        _assert_same(sims, _route_poses(world, 0.5)[:5] + _random_poses(w, 4, seed=1))
        assert _bodies(sims["old"]) == _bodies(sims["new"])
        assert sims["old"].names.keys() == sims["new"].names.keys()
        drives = [_drive(sim) for sim in (sims["old"], sims["new"])]
        assert drives[0][0], "the drives should hit something"
        assert drives[0][0] == drives[1][0]
        np.testing.assert_array_equal(drives[0][1], drives[1][1])
    finally:
        for s in sims.values():
            s.close()


@pytest.mark.slow
@pytest.mark.parametrize("world", sorted(ROUTES))
def test_culled_mesh_same_pixels_everywhere(world, monkeypatch):
    """200 random free poses and the route's poses every 5 cm: bit for bit the same."""
    sims = _pair(world, monkeypatch)
    try:
        _assert_same(sims, _random_poses(sims["new"].world, 200, seed=11))
        _assert_same(sims, _route_poses(world, 0.05))
    finally:
        for s in sims.values():
            s.close()


def _box(name, x0, x1, y0, y1, z1, z0=0.0):
    return Box(name, x0, x1, y0, y1, z1, zmin=z0, material="plaster")


def test_hidden_faces_on_a_made_up_world():
    """Outer sides of the outer walls, a box's faces inside another box (all of a small box in a
    big one, the west face of a box overlapping the big one's east side, a decal's back against
    the big one) and tops above the highest eye are hidden; the decal's front and sides, the
    other faces of the overlapping boxes, the floor and the ceiling are not."""
    walls = [_box("wall_w", -3.1, -3.0, -3.1, 3.1, 2.0), _box("wall_e", 3.0, 3.1, -3.1, 3.1, 2.0)]
    big = _box("big", 0.0, 1.0, 0.0, 1.0, 1.0)
    small = _box("small", 0.2, 0.4, 0.2, 0.4, 0.5)            # wholly inside big
    decal = Box("decal", 0.3, 0.7, -0.01, 0.0, 0.8, zmin=0.2)   # on big's south face, outside
    other = _box("other", 0.9, 1.5, 0.5, 0.7, 0.3)              # overlaps big's east side
    tall = _box("tall", -2.0, -1.9, -2.0, -1.9, 12.0)           # top above EYE_TOP
    w = World("made_up", 0, (-3.0, 3.0, -3.0, 3.0), 2.0, [*walls, big, small, other, tall],
              [decal], texture={"contrast": 1.0, "texel": 0.05})
    faces = build.world_faces(w)
    hidden = dict(zip([(f.box, f.normal) for f in faces], build.hidden_faces(w, faces),
                      strict=True))
    assert hidden[("wall_w", (-1.0, 0.0, 0.0))] and hidden[("wall_e", (1.0, 0.0, 0.0))]
    assert not hidden[("wall_w", (1.0, 0.0, 0.0))] and not hidden[("wall_e", (-1.0, 0.0, 0.0))]
    assert all(h for (box, _), h in hidden.items() if box == "small")
    inside = {("other", (-1.0, 0.0, 0.0)), ("decal", (0.0, 1.0, 0.0))}  # the decal's back
    assert all(hidden[k] for k in inside)
    assert not any(h for k, h in hidden.items()
                   if k[0] in ("big", "other", "decal") and k not in inside)
    assert hidden[("tall", (0.0, 0.0, 1.0))] and not hidden[("tall", (1.0, 0.0, 0.0))]
    assert not hidden[("floor", (0.0, 0.0, 1.0))] and not hidden[("ceiling", (0.0, 0.0, -1.0))]
    assert sum(build.hidden_faces(w, faces, eye_top=20.0)) == sum(hidden.values()) - 1


def test_mesh_subset_copies_the_numbers_and_rejects_other_meshes(tmp_path):
    from mbnav.sim import textures

    w = make_world("apartment_textured", 0)
    faces = build.world_faces(w)
    png, obj = textures.load_or_build(faces, w.seed, w.texture["texel"], w.texture["contrast"])
    text = obj.read_text()
    sub = build.mesh_subset(text, [3, 1])
    lines = text.splitlines()
    v = [x for x in lines if x.startswith("v ")]
    vt = [x for x in lines if x.startswith("vt ")]
    sv = [x for x in sub.splitlines() if x.startswith("v ")]
    svt = [x for x in sub.splitlines() if x.startswith("vt ")]
    assert sv == v[12:16] + v[4:8] and svt == vt[12:16] + vt[4:8]
    assert sum(x.startswith("f ") for x in sub.splitlines()) == 4
    with pytest.raises(ValueError, match="must have four v and vt"):
        build.mesh_subset("v 0 0 0\nf 1 1 1\n", [0])
