"""PyBullet simulation: world geometry, robot, camera (PyBullet + numpy only; no torch)."""

import os as _os
import sys as _sys


def _import_pybullet_quietly() -> None:
    """Import PyBullet with fd 2 pointed at /dev/null: its C module prints a ``pybullet build
    time`` banner on stderr, which would make every one-line error two lines."""
    if "pybullet" in _sys.modules:
        return
    _sys.stderr.flush()
    saved, null = _os.dup(2), _os.open(_os.devnull, _os.O_WRONLY)
    try:
        _os.dup2(null, 2)
        import pybullet  # noqa: F401
    finally:
        _os.dup2(saved, 2)
        _os.close(saved)
        _os.close(null)


_import_pybullet_quietly()

# The world modules register their worlds with mbnav.sim.worlds as they are imported.
from mbnav.sim import textures  # noqa: E402
from mbnav.sim.apartment import apartment, apartment_textured, empty_room  # noqa: E402
from mbnav.sim.simulation import Simulation  # noqa: E402
from mbnav.sim.tussocks import tussocks  # noqa: E402
from mbnav.sim.world import Box, World  # noqa: E402
from mbnav.sim.worlds import WORLD_OPTIONS, WORLDS, make_world, register_world  # noqa: E402

__all__ = ["WORLDS", "WORLD_OPTIONS", "Box", "Simulation", "World", "apartment",
           "apartment_textured", "empty_room", "make_world", "register_world", "textures",
           "tussocks"]
