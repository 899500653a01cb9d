"""The mushroom body: an encoder (PN→KC) composed with a readout (stored memory, MBON, ...).

Any encoder and readout with the members of :class:`mbnav.models.protocols.Encoder` and
:class:`~mbnav.models.protocols.Readout` fit; the readout itself checks that it can read the
encoder's codes (``readout.check_encoder``) and gives its memory's entropy bound.

    learn(x):   readout.learn(encoder(x))
    novelty(x): readout.novelty(encoder(x))

For FlyHash with a Hamming stored memory and a few uint8 views (the closed loop's left/right
pair), :meth:`MushroomBody.novelty` takes a fused path instead: one compiled call from the
pixels to the packed codes and their least Hamming distance to the stored packed codes
(:meth:`mbnav.models.encoders.FlyHash.packed_novelty`). Its novelties are bit-identical to the
plain path's; ``fast_path=False`` keeps the plain path.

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

from mbnav.models._validate import as_pixels
from mbnav.models.memory import StoredMemory
from mbnav.models.protocols import Encoder, Readout, check_encoder, check_readout, require_learned


class MushroomBody(nn.Module):
    """``MushroomBody(encoder, readout)``: an :class:`Encoder` and a :class:`Readout`.

    The readout may refuse the encoder (``readout.check_encoder``): an MBON needs a binary
    encoder of the same width (``readout.n_kc == encoder.n_out``), Hamming distance binary codes.
    """

    def __init__(self, encoder: Encoder, readout: Readout, fast_path: bool = True):
        super().__init__()
        check_encoder(encoder)
        check_readout(readout)
        readout.check_encoder(encoder)
        self.encoder, self.readout = encoder, readout
        self.fast_path = bool(fast_path)

    def encode(self, x) -> torch.Tensor:
        """Codes of x (B, n_pn) or (n_pn,): bool (B, n_kc) for hashes, float32 for pixels."""
        return self.encoder(x)

    def learn(self, x) -> None:
        """Store (or depress the weights of) the views x (B, n_pn) or (n_pn,)."""
        self.readout.learn(self.encoder(x))

    def novelty(self, x) -> torch.Tensor:
        """Novelty of the views x: (B,) float32 (0-d for a single 1-D view)."""
        d = self.fused_novelty(x) if self.fast_path else None
        if d is not None:
            return d
        require_learned(self.readout.n_learned)
        return self.readout.novelty(self.encoder(x))

    def fused_novelty(self, x) -> torch.Tensor | None:
        """The fused FlyHash + Hamming stored-memory novelty, or None where it does not apply
        (nothing learned included: the plain path then raises)."""
        enc, mem = self.encoder, self.readout
        if not (hasattr(enc, "packed_novelty") and type(mem) is StoredMemory):
            return None
        items = mem.hamming_items()
        if items is None or mem.n != enc.n_out:  # the plain path raises on a width mismatch
            return None
        arr, was_1d = as_pixels(x, enc.n_pn)
        res = enc.packed_novelty(arr, items)
        if res is None:
            return None
        d = torch.from_numpy(res[1])
        return d[0] if was_1d else d

    def reset(self) -> None:
        """Forget what was learned (the encoder's W is fixed and kept)."""
        self.readout.reset()

    @property
    def n_learned(self) -> int:
        return self.readout.n_learned

    def size_bits(self) -> dict:
        """{"weights", "memory", "entropy_bound"} in bits.

        weights: the encoder's W as the paper counts it (Table 1: FlyHash N_PN·N_KC, LSH
        64·N_PN·N_KC, perfect memory 0). memory: ``readout.size_bits()``. entropy_bound:
        ``readout.entropy_bound_bits(encoder)``, the Shannon bound of the memory under i.i.d.
        Bernoulli(κ) bits — n_items·N_KC·H(κ) for stored hashes, the MBON weight entropy
        (:func:`mbnav.theory.mbon_entropy_bits`), and the raw size for pixels (no bound claimed).
        """
        return {"weights": int(self.encoder.weight_bits()),
                "memory": int(self.readout.size_bits()),
                "entropy_bound": float(self.readout.entropy_bound_bits(self.encoder))}

    def extra_repr(self) -> str:
        return f"n_learned={self.n_learned}"
