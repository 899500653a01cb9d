"""Turn a :class:`~mbnav.sim.world.World` into PyBullet bodies in one client.

Obstacles get a box collision shape and a coloured box visual; decor panels are visual-only;
the floor is a thin slab (the only body a wheel may touch without it counting as a collision) and
the ceiling a slab just above the walls. Flat colours only: TinyRenderer samples textures without
filtering, so fine textures alias at the camera's small resolution.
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


def build(client: int, world: World) -> tuple[int, dict[int, str]]:
    """Create the world's bodies; return (floor body id, {body id: name} of collidable bodies)."""
    xmin, xmax, ymin, ymax = world.bounds
    m = 0.5
    floor = Box("floor", xmin - m, xmax + m, ymin - m, ymax + m, 0.0, world.floor_rgb, zmin=-0.1)
    floor_id = _body(client, floor, collide=True)
    p.changeDynamics(floor_id, -1, lateralFriction=1.0, spinningFriction=0.0, rollingFriction=0.0,
                     physicsClientId=client)
    names = {}
    if world.ceiling_rgb is not None:
        ceil = Box("ceiling", xmin - m, xmax + m, ymin - m, ymax + m, world.height + 0.1,
                   world.ceiling_rgb, zmin=world.height)
        _body(client, ceil, collide=False)
    for b in world.obstacles:
        names[_body(client, b, collide=True)] = b.name
    for b in world.decor:
        _body(client, b, collide=False)
    return floor_id, names
