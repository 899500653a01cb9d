"""Turn a :class:`~mbnav.sim.world.World` into PyBullet bodies in one client.

Obstacles get a box collision shape and a coloured box visual; decor panels are visual-only;
the floor is a thin slab (the only body a wheel may touch without it counting as a collision) and
the ceiling a slab just above the walls. Flat colours only: TinyRenderer samples textures without
filtering, so fine textures alias at the camera's small resolution.

Creation order is draw order. TinyRenderer draws bodies in the order they were created and runs
its (costly) fragment shader on every pixel that passes the depth test at that moment, so a big
wall drawn before the sofa in front of it is shaded twice where they overlap. Bodies are
therefore created small first (by their largest face), then the ceiling, then the floor: the
depth test then rejects most hidden pixels of the big room shell before they are shaded. The
image does not depend on the order (benchmarks/bench_step.py and tests/test_sim_world.py
check it pixel for pixel); the render is about 1.2× faster.
"""

from __future__ import annotations

import pybullet as p

from mbnav.sim.world import Box, World


def _body(client: int, box: Box, collide: bool) -> int:
    he = box.half_extents
    rgba = [*box.rgb, 1.0]
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=rgba, physicsClientId=client)
    col = (p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=client)
           if collide else -1)
    return p.createMultiBody(baseMass=0, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
                             basePosition=box.center, physicsClientId=client)


def _largest_face(box: Box) -> float:
    hx, hy, hz = box.half_extents
    return max(hx * hy, hx * hz, hy * hz)


def build(client: int, world: World, small_first: bool = True) -> tuple[int, dict[int, str]]:
    """Create the world's bodies; return (floor body id, {body id: name} of collidable bodies).

    ``small_first=False`` creates them as listed (floor, ceiling, obstacles, decor): the same
    image, rendered more slowly; kept to test that the order changes nothing but the time."""
    xmin, xmax, ymin, ymax = world.bounds
    m = 0.5
    floor = Box("floor", xmin - m, xmax + m, ymin - m, ymax + m, 0.0, world.floor_rgb, zmin=-0.1)
    ceil = (Box("ceiling", xmin - m, xmax + m, ymin - m, ymax + m, world.height + 0.1,
                world.ceiling_rgb, zmin=world.height) if world.ceiling_rgb is not None else None)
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
    p.changeDynamics(floor_id, -1, lateralFriction=1.0, spinningFriction=0.0, rollingFriction=0.0,
                     physicsClientId=client)
    return floor_id, names
