"""mbnav: insect-inspired visual route following with mushroom-body models.

Layers (dependencies point one way): ``run`` -> ``nav`` -> (``models``, ``sim``);
``analysis`` reads result files only. ``models`` imports neither Hydra nor PyBullet;
``sim`` imports no torch.
"""

__version__ = "0.1.0"
