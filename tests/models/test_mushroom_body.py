"""MushroomBody = encoder ∘ readout: every combination, sizes, and FlyHash codes vs the theory."""

import math

import numpy as np
import pytest
import torch

from mbnav import theory
from mbnav.models import LSH, MBON, FlyHash, MushroomBody, PerfectMemory, StoredMemory

N_PN = 726
ENCODERS = {
    "flyhash": lambda: FlyHash(N_PN, 2000, kappa=0.05, seed=0),
    "flyhash_dense": lambda: FlyHash(N_PN, 1000, kappa=0.5, seed=1),
    "lsh": lambda: LSH(N_PN, 1000, seed=0),
    "perfect": lambda: PerfectMemory(N_PN),
}


def views(n, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (n, N_PN), dtype=np.uint8)


def readouts(encoder):
    """Every readout that fits the encoder (the MBON at rate 1: below 1 a view's weights are only
    depressed, not silenced, so its novelty is small but not 0; tested separately)."""
    yield StoredMemory()
    for metric in ("euclidean", "l1", "cosine"):
        yield StoredMemory(metric=metric)
    if encoder.binary:
        yield StoredMemory(metric="hamming")
        yield MBON(encoder.n_out)


@pytest.mark.parametrize("name", ENCODERS)
def test_stored_item_novelty_zero_for_every_readout(name):
    train, other = views(25), views(10, seed=1)
    for readout in readouts(ENCODERS[name]()):
        mb = MushroomBody(ENCODERS[name](), readout)
        mb.learn(train)
        nov = mb.novelty(train)
        assert nov.dtype == torch.float32 and nov.shape == (25,)
        assert (nov.abs() < 1e-6).all(), (name, readout)
        if isinstance(readout, StoredMemory):  # an MBON at κ = 0.5 saturates after 25 views
            assert (mb.novelty(other) > 0).all(), (name, readout)
        assert mb.novelty(train[3]).shape == ()
        mb.reset()
        assert mb.n_learned == 0


@pytest.mark.parametrize("name", ["flyhash", "lsh"])
def test_mbon_partial_rate_learned_views_less_novel(name):
    mb = MushroomBody(ENCODERS[name](), MBON(ENCODERS[name]().n_out, learning_rate=0.5))
    mb.learn(views(25))
    assert mb.novelty(views(25)).mean() < 0.8 * mb.novelty(views(25, seed=1)).mean()


@pytest.mark.parametrize("name", ["flyhash", "lsh", "perfect"])
def test_nearby_view_more_familiar_than_random(name):
    mb = MushroomBody(ENCODERS[name](), StoredMemory())
    train = views(25)
    mb.learn(train)
    rng = np.random.default_rng(2)
    near = np.clip(train.astype(int) + rng.integers(-3, 4, train.shape), 0, 255).astype(np.uint8)
    assert mb.novelty(near).mean() < mb.novelty(views(25, seed=3)).mean()


def test_size_bits():
    mb = MushroomBody(FlyHash(N_PN, 32000, kappa=0.05, seed=0), StoredMemory())
    mb.learn(views(25))
    sizes = mb.size_bits()
    assert sizes["weights"] == N_PN * 32000
    assert sizes["memory"] == 25 * 32000
    assert sizes["entropy_bound"] == pytest.approx(25 * 32000 * 0.28639695711595625)
    model = theory.model_size_bits("flyhash", "memory", N_PN, 32000, 25, kappa=0.05)
    assert model["memory"] == sizes["memory"] and model["weights"] == sizes["weights"]
    lsh = MushroomBody(LSH(N_PN, 100), MBON(100))
    lsh.learn(views(3))
    assert lsh.size_bits() == {"weights": 64 * N_PN * 100, "memory": 100,
                               "entropy_bound": pytest.approx(100 * theory.entropy(1 - 0.5**3))}
    pm = MushroomBody(PerfectMemory(N_PN), StoredMemory())
    pm.learn(views(25))
    assert pm.size_bits() == {"weights": 0, "memory": 25 * 726 * 8, "entropy_bound": 145200.0}


def test_bad_combinations():
    with pytest.raises(ValueError, match=r"^encoder='PerfectMemory' is invalid: must be a binary"):
        MushroomBody(PerfectMemory(N_PN), MBON(N_PN))
    with pytest.raises(ValueError, match=r"^readout\.n_kc=99 is invalid: must be equal to"):
        MushroomBody(LSH(N_PN, 100), MBON(99))
    with pytest.raises(ValueError, match=r"^readout\.metric='hamming' is invalid"):
        MushroomBody(PerfectMemory(N_PN), StoredMemory(metric="hamming"))
    with pytest.raises(ValueError, match=r"^readout='dict' is invalid"):
        MushroomBody(LSH(N_PN, 100), {})
    mb = MushroomBody(LSH(N_PN, 100), StoredMemory())
    with pytest.raises(ValueError, match=r"^n_learned=0 is invalid: must be >= 1"):
        mb.novelty(views(1))
    with pytest.raises(ValueError, match=r"^x\.shape=\(2, 700\) is invalid"):
        mb.learn(np.zeros((2, 700), np.uint8))
    with pytest.raises(ValueError, match=r"^x=.* is invalid: must be finite"):
        mb.learn(np.full((2, N_PN), np.nan))


def test_flyhash_codes_of_random_images_are_not_independent():
    """The capacity formula assumes each KC fires independently with probability κ. FlyHash codes
    of random uint8 images do not: fan-in is Binomial(N_PN, θ), and KCs with more inputs have
    larger sums, so they win k-WTA far more often. p_err is then much larger than the formula's
    (measured ≈ 0.4 against 0.010 at N_KC = 330, κ = 0.05, m = 25). The formula is checked on
    independent codes in test_readouts.py."""
    n_kc, kappa, m = 330, 0.05, 25
    enc = FlyHash(N_PN, n_kc, kappa=kappa, seed=0)
    codes = enc(views(2000, seed=4)).numpy()
    rate = codes.mean(0)
    fan = enc.projection.fan_in.numpy()
    assert np.corrcoef(rate, fan)[0, 1] > 0.6  # firing rate follows fan-in
    assert rate.max() > 10 * kappa and (rate == 0).mean() > 0.3
    mb = MushroomBody(enc, MBON(n_kc))
    familiar = []
    for s in range(40):
        mb.reset()
        mb.learn(views(m, seed=100 + s))
        familiar.append((mb.novelty(views(50, seed=1000 + s)) == 0).float().mean().item())
    measured, se = np.mean(familiar), np.std(familiar, ddof=1) / math.sqrt(len(familiar))
    assert measured > theory.p_err(m, n_kc, kappa) + 10 * se
    assert measured > 10 * theory.p_err(m, n_kc, kappa)


@pytest.mark.parametrize("module", ["mbnav.models.encoders", "mbnav.models.kwta",
                                    "mbnav.models.memory", "mbnav.models.mbon",
                                    "mbnav.models.mushroom_body", "mbnav.theory"])
def test_docstring_examples_run(module):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0


def test_benchmark_measure_runs():
    from mbnav.measure.timing import format_table, measure

    rows = measure(300, repeats=1, number=1)
    assert {r["operation"] for r in rows} == {"encode", "novelty", "step"}
    assert all(r["us_per_call"] > 0 and r["cpu_us_per_call"] >= 0 for r in rows)
    assert "flyhash k=0.05" in format_table(rows)


def test_models_copy_pickle_and_reload():
    import copy
    import io
    import pickle

    x = views(2)
    for enc in (FlyHash(N_PN, 2000, seed=0), LSH(N_PN, 300, seed=0)):
        mb = MushroomBody(enc, MBON(enc.n_out))
        mb.learn(x)
        codes = mb.encode(x)  # builds the encoder's lazy caches first
        for clone in (copy.deepcopy(mb), pickle.loads(pickle.dumps(mb))):
            assert torch.equal(clone.encode(x), codes)
            assert (clone.novelty(x) == 0).all()
    buf = io.BytesIO()
    torch.save(FlyHash(N_PN, 2000, seed=0).state_dict(), buf)
    buf.seek(0)
    loaded = FlyHash(N_PN, 2000, seed=0)
    loaded.load_state_dict(torch.load(buf))
    assert torch.equal(loaded(x), FlyHash(N_PN, 2000, seed=0)(x))
    # a cache built from old buffers must not survive an in-place change of them
    enc = FlyHash(N_PN, 2000, seed=0)
    enc(x)
    enc.projection.indices.copy_((enc.projection.indices + 1) % N_PN)  # rows stay distinct
    a = torch.from_numpy(x).float() @ enc.to_dense().T
    assert torch.equal(enc.activations(x), a)
