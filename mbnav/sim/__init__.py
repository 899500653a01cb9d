"""PyBullet simulation: world geometry, robot, camera (PyBullet + numpy only; no torch)."""

from mbnav.sim.apartment import apartment, empty_room, make_world
from mbnav.sim.simulation import Simulation
from mbnav.sim.world import Box, World

__all__ = ["Box", "Simulation", "World", "apartment", "empty_room", "make_world"]
