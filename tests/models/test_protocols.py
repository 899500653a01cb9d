"""The Encoder and Readout protocols: shipped parts satisfy them, and a readout defined
elsewhere (here, in this test) plugs into MushroomBody without editing it."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mbnav.config import fail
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


def test_check_built_names_every_missing_member_in_one_line():
    from mbnav.models.protocols import check_built, missing_members

    class Bare(torch.nn.Module):               # an nn.Module without its own forward
        n_pn = 726

    assert missing_members(Bare(), Encoder) == ["n_out", "binary", "kappa", "weight_bits",
                                                "__call__"]
    with pytest.raises(ValueError, match=r"^encoder\._target_=m\.Bare is invalid: must provide "
                       r"n_out \(int: code width\), binary \(bool\), kappa \(float or None\), "
                       r"weight_bits\(\) -> int, forward\(x\) -> codes \(B, n_out\) \(Bare has "
                       r"not; the Encoder protocol"):
        check_built(Bare(), Encoder, "encoder._target_", "m.Bare")
    for enc in (FlyHash(726, 100, kappa=0.1), LSH(726, 100), PerfectMemory(726)):
        check_built(enc, Encoder, "encoder._target_", "x", n_pn=726)
    with pytest.raises(ValueError, match=r"must have n_pn = 700, the pixels of a view \(it is 726"):
        check_built(PerfectMemory(726), Encoder, "encoder._target_", "x", n_pn=700)
    check_built(TwoNearest(), Readout, "readout._target_", "x")
    assert missing_members(StoredMemory(), Readout) == []


def test_locate_and_constructor_arguments():
    from mbnav.models.protocols import constructor_arguments, locate

    assert locate("mbnav.models.FlyHash", "k") is FlyHash
    assert locate("mbnav.models.FlyHash.weight_bits", "k") is FlyHash.weight_bits
    assert constructor_arguments(FlyHash) == (["n_pn", "n_kc", "kappa", "fan_in", "seed"],
                                              ["n_pn", "n_kc"])
    assert constructor_arguments(lambda **kw: None) is None        # any key may be right
    with pytest.raises(ValueError, match=r"^k=mbnav\.models\.Nope is invalid: must be "
                       r"importable: module mbnav\.models has no Nope$"):
        locate("mbnav.models.Nope", "k")
    with pytest.raises(ValueError, match=r"^k=mbnav\.nope\.X is invalid: must be importable"):
        locate("mbnav.nope.X", "k")
