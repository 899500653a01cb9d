"""Mushroom-body models (torch only; no Hydra, no PyBullet).

Encoders ``FlyHash``, ``LSH``, ``PerfectMemory``; readouts ``StoredMemory``, ``MBON`` and its
variants ``BilateralMBON``, ``OpponentMBON``, and the familiarity network
``InfoMax`` (Baddeley et al. 2012); the model ``MushroomBody(encoder, readout)``, which takes
any :class:`Encoder` and :class:`Readout` (mbnav.models.protocols). See docs/architecture.md
(## mbnav.models); an encoder or readout of one's own in ``python -m mbnav.run``:
docs/own_model.md.
"""

from mbnav.models.bilateral import BilateralMBON
from mbnav.models.encoders import LSH, FlyHash, PerfectMemory
from mbnav.models.infomax import InfoMax
from mbnav.models.kwta import kwta
from mbnav.models.mbon import MBON
from mbnav.models.memory import StoredMemory
from mbnav.models.mushroom_body import MushroomBody
from mbnav.models.opponent import OpponentMBON
from mbnav.models.protocols import Encoder, Readout

__all__ = ["FlyHash", "LSH", "PerfectMemory", "StoredMemory", "MBON", "MushroomBody", "kwta",
           "BilateralMBON", "OpponentMBON", "InfoMax", "Encoder", "Readout"]
