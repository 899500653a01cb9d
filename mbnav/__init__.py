"""mbnav: insect-inspired visual route following with mushroom-body models.

Layers (dependencies point one way): ``run`` -> ``nav`` -> (``models``, ``sim``);
``analysis`` reads result files only. ``models`` imports neither Hydra nor PyBullet;
``sim`` imports no torch.
"""

__version__ = "0.1.0"

#: The world that experiments, benchmarks and ``mbnav.sim.Simulation`` use unless told otherwise
#: (conf/world/apartment_textured.yaml); ``"apartment"`` is the same layout in flat colours.
#: Here, not in ``mbnav.sim``, so that naming it imports no PyBullet.
DEFAULT_WORLD = "apartment_textured"
