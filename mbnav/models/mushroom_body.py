"""The mushroom body: an encoder (PN→KC) composed with a readout (stored memory or MBON).

    learn(x):   readout.learn(encoder(x))
    novelty(x): readout.novelty(encoder(x))

Example:
    >>> import numpy as np
    >>> from mbnav.models import FlyHash, StoredMemory
    >>> mb = MushroomBody(FlyHash(726, 1000, kappa=0.1, seed=0), StoredMemory())
    >>> views = np.random.default_rng(0).integers(0, 256, (3, 726), dtype=np.uint8)
    >>> mb.learn(views)
    >>> mb.novelty(views).tolist()
    [0.0, 0.0, 0.0]
"""

from __future__ import annotations

import torch
from torch import nn

from mbnav import theory
from mbnav.checks import fail
from mbnav.models.bilateral import BilateralMBON
from mbnav.models.encoders import check_encoder
from mbnav.models.mbon import MBON
from mbnav.models.memory import StoredMemory
from mbnav.models.opponent import OpponentMBON

MBON_READOUTS = (MBON, BilateralMBON, OpponentMBON)  # readouts of KC weights: binary codes only


class MushroomBody(nn.Module):
    """``MushroomBody(encoder, readout)``.

    An MBON readout needs a binary encoder of the same width (``readout.n_kc == encoder.n_out``).
    """

    def __init__(self, encoder: nn.Module, readout: nn.Module):
        super().__init__()
        check_encoder(encoder)
        if not isinstance(readout, (StoredMemory, *MBON_READOUTS)):
            raise fail("readout", type(readout).__name__, "a StoredMemory or an MBON readout")
        if isinstance(readout, MBON_READOUTS):
            if not encoder.binary:
                raise fail("encoder", type(encoder).__name__, "a binary encoder (FlyHash or "
                           f"LSH) when readout is {type(readout).__name__}")
            if readout.n_kc != encoder.n_out:
                raise fail("readout.n_kc", readout.n_kc, f"equal to encoder.n_out={encoder.n_out}")
        if isinstance(readout, StoredMemory) and readout.metric == "hamming" and not encoder.binary:
            raise fail("readout.metric", "hamming", "a real metric (auto, euclidean, l1, cosine) "
                       f"for the non-binary encoder {type(encoder).__name__}")
        self.encoder, self.readout = encoder, readout

    def encode(self, x) -> torch.Tensor:
        """Codes of x (B, n_pn) or (n_pn,): bool (B, n_kc) for hashes, float32 for pixels."""
        return self.encoder(x)

    def learn(self, x) -> None:
        """Store (or depress the weights of) the views x (B, n_pn) or (n_pn,)."""
        self.readout.learn(self.encoder(x))

    def novelty(self, x) -> torch.Tensor:
        """Novelty of the views x: (B,) float32 (0-d for a single 1-D view)."""
        if self.readout.n_learned == 0:
            raise fail("n_learned", 0, ">= 1: learn something before asking for novelty")
        return self.readout.novelty(self.encoder(x))

    def reset(self) -> None:
        """Forget what was learned (the encoder's W is fixed and kept)."""
        self.readout.reset()

    @property
    def n_learned(self) -> int:
        return self.readout.n_learned

    def size_bits(self) -> dict:
        """{"weights", "memory", "entropy_bound"} in bits.

        weights: the encoder's W as the paper counts it (Table 1: FlyHash N_PN·N_KC, LSH
        64·N_PN·N_KC, perfect memory 0). memory: ``readout.size_bits()``. entropy_bound: the
        Shannon bound of the memory under i.i.d. Bernoulli(κ) bits — n_items·N_KC·H(κ) for
        stored hashes, the MBON weight entropy (:func:`mbnav.theory.mbon_entropy_bits`), and
        the raw size for pixels (no bound claimed).
        """
        enc, ro = self.encoder, self.readout
        memory = ro.size_bits()
        weights = enc.weight_bits() if hasattr(enc, "weight_bits") else 0
        if hasattr(ro, "entropy_bound_bits"):
            bound = ro.entropy_bound_bits(enc.kappa)
        elif isinstance(ro, MBON):
            bound = theory.mbon_entropy_bits(ro.n_kc, enc.kappa, ro.n_learned, ro.learning_rate)
        elif enc.binary:
            bound = ro.n_learned * enc.n_out * theory.entropy(enc.kappa)
        else:
            bound = float(memory)
        return {"weights": int(weights), "memory": int(memory), "entropy_bound": float(bound)}

    def extra_repr(self) -> str:
        return f"n_learned={self.n_learned}"
