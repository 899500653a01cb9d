"""The Encoder and Readout protocols: shipped parts satisfy them, and a readout defined
elsewhere (here, in this test) plugs into MushroomBody without editing it."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mbnav.checks import fail
from mbnav.models import (
    LSH,
    MBON,
    Encoder,
    FlyHash,
    MushroomBody,
    PerfectMemory,
    Readout,
    StoredMemory,
)
from mbnav.models.protocols import require_learned


class TwoNearest:
    """A readout from outside mbnav.models: novelty = mean Hamming distance to the 2 nearest
    stored codes. Needs binary codes."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.items, self.n_learned = [], 0

    def learn(self, codes):
        self.items += list(torch.as_tensor(codes).reshape(-1, codes.shape[-1]))
        self.n_learned = len(self.items)

    def novelty(self, codes):
        require_learned(self.n_learned)
        stored = torch.stack(self.items)
        d = (codes[:, None, :] != stored[None]).sum(-1).float()      # (B, M)
        return d.topk(min(2, len(self.items)), largest=False).values.mean(1)

    def size_bits(self):
        return sum(len(c) for c in self.items)

    def check_encoder(self, encoder):
        if not encoder.binary:
            raise fail("encoder", type(encoder).__name__, "binary for TwoNearest")

    def entropy_bound_bits(self, encoder):
        return float(self.size_bits())


def test_shipped_parts_satisfy_the_protocols():
    for enc in (FlyHash(726, 100, kappa=0.1), LSH(726, 100), PerfectMemory(726)):
        assert isinstance(enc, Encoder) and not isinstance(enc, Readout)
    for ro in (StoredMemory(), MBON(100)):
        assert isinstance(ro, Readout) and not isinstance(ro, Encoder)


def test_a_new_readout_plugs_in_without_editing_mushroom_body():
    rng = np.random.default_rng(0)
    views = rng.integers(0, 256, (4, 726), dtype=np.uint8)
    enc = FlyHash(726, 500, kappa=0.1, seed=0)
    mb = MushroomBody(enc, TwoNearest())
    mb.learn(views)
    codes = enc(views)
    ham = (codes[:, None] != codes[None]).sum(-1).float()            # (4, 4), zero diagonal
    expect = ham.sort(1).values[:, :2].mean(1)                        # itself (0) and the nearest
    assert torch.equal(mb.novelty(views), expect) and (expect > 0).all()
    assert mb.size_bits() == {"weights": enc.weight_bits(), "memory": 4 * 500,
                              "entropy_bound": 2000.0}
    with pytest.raises(ValueError, match=r"^encoder='PerfectMemory' is invalid: must be binary"):
        MushroomBody(PerfectMemory(726), TwoNearest())                # the readout's own check
    mb.reset()
    with pytest.raises(ValueError, match=r"^n_learned=0 is invalid: must be >= 1"):
        mb.novelty(views)


def test_missing_members_are_named():
    class Half:
        n_learned = 0

        def learn(self, codes): ...

    with pytest.raises(ValueError, match=r"^readout='Half' is invalid: must be a readout with "
                       r"\.novelty \(the Readout protocol"):
        MushroomBody(LSH(726, 50), Half())

    class NoBound:                      # a readout written before the protocol had the bound
        n_learned = 0
        learn = novelty = reset = size_bits = check_encoder = TwoNearest.learn

    with pytest.raises(ValueError, match=r"^readout='NoBound' is invalid: .*\.entropy_bound_bits"):
        MushroomBody(LSH(726, 50), NoBound())

    class NoWeights:
        n_pn, n_out, binary, kappa = 726, 726, False, None

        def __call__(self, x):
            return torch.as_tensor(x, dtype=torch.float32)

    with pytest.raises(ValueError, match=r"^encoder='NoWeights' is invalid: must be an encoder "
                       r"with \.weight_bits"):
        MushroomBody(NoWeights(), StoredMemory())
