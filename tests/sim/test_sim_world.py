"""World geometry, simulation construction and bad-input errors (mbnav.sim)."""

import json
from dataclasses import replace

import numpy as np
import pytest

from mbnav.sim import Simulation, apartment, make_world


def test_apartment_layout_and_seed_determinism():
    w0, w0b, w1 = apartment(0), apartment(0), apartment(1)
    assert w0.bounds == (-4.02, 1.94, -4.12, 3.51)
    assert w0.to_dict() == w0b.to_dict()
    assert w0.to_dict() != w1.to_dict()  # colours / pictures differ with the seed
    names = {b.name for b in w0.obstacles}
    assert {"bed", "sofa", "counter", "wall_bed_east_m", "wardrobe"} <= names
    assert sum(b.name.startswith("window") for b in w0.decor) == 6
    assert sum(b.name.startswith("picture") for b in w0.decor) == 10
    json.dumps(w0.to_dict())


def test_is_free_and_occupancy_agree():
    w = apartment(0)
    assert w.is_free(-0.2, 0.9, 0.28)          # route start
    assert not w.is_free(-3.7, -1.0, 0.1)      # on the bed
    assert not w.is_free(-2.08, 0.0, 0.1)      # in the bedroom wall
    assert w.is_free(-2.08, 0.95, 0.28)        # in the doorway
    assert not w.is_free(5.0, 0.0, 0.0)        # outside
    grid, (x0, y0), res = w.occupancy(0.05)
    assert grid.shape == (int(np.ceil(7.63 / 0.05)), int(np.ceil(5.96 / 0.05)))
    i, j = int((0.9 - y0) / res), int((-0.2 - x0) / res)
    assert not grid[i, j]
    i, j = int((-1.0 - y0) / res), int((-3.7 - x0) / res)
    assert grid[i, j]
    inflated, _, _ = w.occupancy(0.05, inflate=0.28)
    assert inflated.sum() > grid.sum()
    with pytest.raises(ValueError, match="resolution"):
        w.occupancy(0.0)


@pytest.mark.parametrize("kwargs, match", [
    ({"fov_deg": 0.0}, "fov_deg"), ({"fov_deg": 180.0}, "fov_deg"),
    ({"render_size": 32}, "render_size"), ({"control_dt": 0.1003}, "control_dt"),
    ({"world": "castle"}, "world"),
])
def test_bad_simulation_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Simulation(0, **kwargs)


def test_reset_rejects_furniture_and_outside_and_renders():
    with Simulation(0) as sim:
        with pytest.raises(ValueError, match="overlaps bed"):
            sim.reset(-3.7, -1.0, 0.0)
        with pytest.raises(ValueError, match="inside the world"):
            sim.reset(1.9, 0.0, 0.0)
        sim.reset(-0.2, 0.9, np.pi)
        img = sim.render()
        assert img.shape == (48, 48, 3) and img.dtype == np.uint8
        assert img.std() > 10  # a structured view, not a blank frame
        np.testing.assert_array_equal(img, sim.render_at(*sim.pose()))
        assert sim.settings()["fov_deg"] == 90.0


@pytest.mark.parametrize("world_seed", [0, 3])
def test_creation_order_changes_no_pixel(world_seed):
    """Bodies are created small first only to save shading time (mbnav.sim.build): at poses all
    over the apartment, the image is the same pixel for pixel as with the listed order."""
    import pybullet as p

    from mbnav.sim.build import build
    from mbnav.sim.camera import Camera

    world = make_world("apartment", world_seed)
    xmin, xmax, ymin, ymax = world.bounds
    rng = np.random.default_rng(world_seed)
    poses = []
    while len(poses) < 40:
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if world.is_free(x, y, 0.28):
            poses.append((x, y, rng.uniform(-np.pi, np.pi)))
    images, floors = {}, {}
    for small_first in (True, False):
        client = p.connect(p.DIRECT)
        try:
            floor_id, names = build(client, world, small_first=small_first)
            floors[small_first] = (p.getBasePositionAndOrientation(floor_id, client)[0],
                                   sorted(names.values()))
            cam = Camera(client, 48)
            images[small_first] = np.stack([cam.render(*q) for q in poses])
        finally:
            p.disconnect(client)
    assert floors[True] == floors[False]
    assert images[True].std() > 10
    np.testing.assert_array_equal(images[True], images[False])


def test_collision_with_wall_is_reported():
    with Simulation(0, world="empty") as sim:
        sim.reset(4.5, 0.0, 0.0)  # 0.22 m from the east wall's face
        hits = []
        for _ in range(10):
            hits += sim.step(0.3, 0.0)
        assert hits == ["wall_east"]
        assert make_world("empty").is_free(0.0, 0.0, 0.28)


def test_image_column_zero_is_the_robots_left():
    import pybullet as p

    with Simulation(0, world="empty") as sim:
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.3, 0.3, 1.0], rgbaColor=[0, 0, 0, 1],
                                  physicsClientId=sim.client)
        p.createMultiBody(0, -1, vis, [-1.0, 1.5, 1.0], physicsClientId=sim.client)
        img = sim.render_at(0.0, 0.0, np.pi / 2).mean(axis=2)  # heading north: west is left
        assert img[:, :20].mean() < img[:, -20:].mean() - 20
        img = sim.render_at(0.0, 0.0, -np.pi / 2)  # heading south: the box is behind
        assert img.mean(axis=2)[:, :20].mean() == pytest.approx(
            img.mean(axis=2)[:, -20:].mean(), abs=5)


def test_settings_follow_the_world_content():
    """Cache keys (Simulation.settings) change when a world's layout changes under the same
    name and seed, so stale training views are never reused."""
    with Simulation(0) as a, Simulation(1) as b, Simulation(0) as c:
        assert a.settings() == c.settings()
        assert a.settings()["world_digest"] != b.settings()["world_digest"]
        c.world.obstacles[0] = replace(c.world.obstacles[0], rgb=(0.0, 0.0, 0.0))
        assert a.settings()["world_digest"] != c.settings()["world_digest"]


def test_eye_in_a_face_plane_looking_along_it_renders():
    """TinyRenderer never returns when the eye lies in the plane of a face perpendicular to the
    view (the paper route's start, on the dining table's south-face plane, looking north);
    Simulation turns such a heading by 1e-5 rad, and renders every other pose as given."""
    import subprocess
    import sys

    code = ("import math\nfrom mbnav.sim import Simulation\n"
            "with Simulation(0) as s:\n"
            "    a = s.render_at(-1.0, -0.2, math.pi / 2)\n"
            "    b = s.render_at(-1.0, -0.2, math.pi / 2 + 1e-5)\n"
            "    assert (a == b).all()\n"
            "    c = s.render_at(-1.0, -0.25, math.pi / 2)\n"
            "    assert (c == s.camera.render(-1.0, -0.25, math.pi / 2)).all()\n"
            "print('ok')\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.strip().endswith("ok"), p.stderr[-2000:]


@pytest.mark.parametrize("world", ["apartment", "apartment_textured", "tussocks"])
def test_rigid_static_bodies_change_no_trajectory_contact_or_pixel(world, monkeypatch):
    """Static bodies are rigid bodies only to save physics time (mbnav.sim.build): wavy drives
    that hit furniture give the same poses, contacts and images, to the last bit, as with
    static bodies built as fixed-base multibodies (PyBullet's default)."""
    import mbnav.sim.build as build

    def drive(rigid: bool):
        monkeypatch.setattr(build, "RIGID_STATIC", rigid)
        rng = np.random.default_rng(7)
        with Simulation(0, world=world) as sim:
            xmin, xmax, ymin, ymax = sim.world.bounds
            poses, hits, images = [], [], []
            for _ in range(3):
                while True:
                    x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
                    if sim.world.is_free(x, y, 0.6):
                        break
                sim.reset(x, y, rng.uniform(-np.pi, np.pi))
                for w in rng.normal(0.0, 0.6, 60):
                    hits += sim.step(0.6, w)
                    poses.append(sim.pose())
                images.append(sim.render())
        return np.array(poses), hits, np.stack(images)

    rigid, multibody = drive(True), drive(False)
    assert rigid[1], "the drives should hit something"
    np.testing.assert_array_equal(rigid[0], multibody[0])
    assert rigid[1] == multibody[1]
    np.testing.assert_array_equal(rigid[2], multibody[2])
