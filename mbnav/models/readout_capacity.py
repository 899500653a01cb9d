"""The capacity side of an MBON readout, measured on the trained model itself.

For each MBON m whose zero novelty means "familiar" (``readout.memories()``: the MBON, both eyes
of a bilateral pair, the attractive one of an opponent pair) after training:

    silenced   = fraction of weights w_j < 1/2 (at η = 1: the KCs active in some learned view)
    measured   = P(d_m(y) = 0) over ``n_queries`` uniform random images y (false familiar)
    formula    = (1 − κ (1 − κ)^M)^{N_KC}   with M = views m learned (:func:`mbnav.theory.p_err`)

averaged over those MBONs. Random images are not independent of the route views the formula
assumes (see :mod:`mbnav.measure.capacity`), so measured and formula may differ by orders of
magnitude; both are reported. Stored memory has no such quantities (empty dict).

Example:
    >>> import numpy as np
    >>> from mbnav.models import FlyHash, MBON, MushroomBody
    >>> mb = MushroomBody(FlyHash(726, 1000, kappa=0.1, seed=0), MBON(1000))
    >>> mb.learn(np.random.default_rng(0).integers(0, 256, (3, 726), dtype=np.uint8))
    >>> sorted(capacity_stats(mb))
    ['false_familiar', 'false_familiar_theory', 'silenced_fraction']
"""

from __future__ import annotations

import numpy as np

from mbnav import theory
from mbnav.config import check_int


def capacity_stats(model, n_queries: int = 200, seed: int = 0) -> dict[str, float]:
    """{"silenced_fraction", "false_familiar", "false_familiar_theory"} (see module docstring)."""
    check_int("n_queries", n_queries, 1)
    memories = getattr(model.readout, "memories", None)
    if memories is None or model.readout.n_learned == 0:
        return {}
    enc = model.encoder
    rng = np.random.default_rng([seed, 7])
    codes = model.encode(rng.integers(0, 256, (n_queries, enc.n_pn), dtype=np.uint8))
    rows = [(m.silenced_fraction(), float((m.novelty(codes) == 0).float().mean()),
             theory.p_err(m.n_learned, m.n_kc, enc.kappa)) for m in memories()]
    silenced, measured, formula = np.mean(rows, axis=0)
    return {"silenced_fraction": float(silenced), "false_familiar": float(measured),
            "false_familiar_theory": float(formula)}
