"""Measurements that run models or the simulator, for the figures and tables of the docs.

Where :mod:`mbnav.analysis` reads result files only (no torch, no PyBullet), these build what
they measure: :mod:`.views` renders a world's views along a route (``world_stats``, ``ridf``,
``tidf``; PyBullet), :mod:`.photos` passes natural photographs through the robot's vision
pipeline (``reference_photos``), :mod:`.capacity` builds FlyHash encoders and MBONs to measure
false-familiar rates (``capacity_table``; torch), :mod:`.tables` evaluates the paper's Tables 1
and 2 with real codecs and times models (``model_size_table``, ``operation_table``,
``timing_table``), and :mod:`.timing` times encode and novelty (``measure``; imports torch, so
it is not imported here). Torch and PyBullet are imported inside the functions that need them.

They import the library layer :mod:`mbnav.experiment` where they need a config-built model or
simulation, never :mod:`mbnav.cli`; the pure numbers of given views and tables (spectrum slope,
contrast, plots) are :mod:`mbnav.analysis`'s.
"""

from .capacity import capacity_table, false_familiar_rates
from .photos import PHOTOS, SCENES, SURFACES, reference_photos
from .tables import measured_item_bits, model_size_table, operation_table, timing_table
from .views import ANGLES_DEG, OFFSETS_M, ridf, tidf, training_views, unblurred, world_stats

__all__ = [
    "ANGLES_DEG",
    "OFFSETS_M",
    "PHOTOS",
    "SCENES",
    "SURFACES",
    "capacity_table",
    "false_familiar_rates",
    "measured_item_bits",
    "model_size_table",
    "operation_table",
    "reference_photos",
    "ridf",
    "tidf",
    "timing_table",
    "training_views",
    "unblurred",
    "world_stats",
]
