"""Mushroom-body models (torch only; no Hydra, no PyBullet).

Encoders ``FlyHash``, ``LSH``, ``PerfectMemory``; readouts ``StoredMemory``, ``MBON``; the model
``MushroomBody(encoder, readout)``, which takes any :class:`Encoder` and :class:`Readout`
(mbnav.models.protocols). See docs/architecture.md (## mbnav.models).
"""

from mbnav.models.encoders import LSH, FlyHash, PerfectMemory
from mbnav.models.kwta import kwta
from mbnav.models.mbon import MBON
from mbnav.models.memory import StoredMemory
from mbnav.models.mushroom_body import MushroomBody
from mbnav.models.protocols import Encoder, Readout

__all__ = ["FlyHash", "LSH", "PerfectMemory", "StoredMemory", "MBON", "MushroomBody", "kwta",
           "Encoder", "Readout"]
