"""StoredMemory (packed bits, four metrics) and MBON against naive references and the theory."""

import math

import numpy as np
import pytest
import torch

from mbnav import theory
from mbnav.models import MBON, StoredMemory


def naive(q, m, metric):
    """Reference distances by explicit Python loops over (query, item) pairs."""
    q, m = np.asarray(q, np.float64), np.asarray(m, np.float64)
    out = np.zeros((len(q), len(m)))
    for i, a in enumerate(q):
        for j, b in enumerate(m):
            if metric == "hamming":
                out[i, j] = sum(int(u != v) for u, v in zip(a, b, strict=True))
            elif metric == "euclidean":
                out[i, j] = math.sqrt(sum((u - v) ** 2 for u, v in zip(a, b, strict=True)))
            elif metric == "l1":
                out[i, j] = sum(abs(u - v) for u, v in zip(a, b, strict=True))
            else:
                na, nb = math.sqrt(a @ a), math.sqrt(b @ b)
                out[i, j] = (0.0 if na == nb == 0 else 1.0 if na == 0 or nb == 0
                             else 1.0 - (a @ b) / (na * nb))
    return out


@pytest.mark.parametrize("n", [1, 63, 64, 65, 200, 1000])
def test_hamming_matches_naive(n):
    rng = np.random.default_rng(n)
    stored, queries = rng.random((7, n)) < 0.3, rng.random((5, n)) < 0.3
    queries[0] = stored[3]
    mem = StoredMemory()
    mem.learn(torch.from_numpy(stored[:4]))
    mem.learn(stored[4:])  # numpy works too; learning appends
    ref = naive(queries, stored, "hamming")
    np.testing.assert_array_equal(mem.distances(queries), ref)
    assert mem.resolved_metric == "hamming"
    nov = mem.novelty(torch.from_numpy(queries))
    assert nov.dtype == torch.float32 and nov.shape == (5,)
    np.testing.assert_array_equal(nov.numpy(), ref.min(1))
    assert nov[0] == 0 and mem.novelty(queries[1]).shape == ()


@pytest.mark.parametrize("metric", ["euclidean", "l1", "cosine"])
def test_real_metrics_match_naive(metric):
    rng = np.random.default_rng(1)
    stored = rng.integers(0, 256, (6, 40)).astype(np.uint8)
    stored[5] = 0  # a zero vector, for the cosine convention
    queries = np.concatenate([rng.integers(0, 256, (4, 40)), stored[[2, 5]],
                              np.zeros((1, 40))]).astype(np.float32)
    queries[0] *= 0.5  # same direction as nothing stored; a scaled copy of a stored row below
    queries[1] = 3.0 * stored[0]
    mem = StoredMemory(metric=metric)
    mem.learn(stored)
    ref = naive(queries, stored, metric)
    np.testing.assert_allclose(mem.distances(queries), ref, rtol=1e-9, atol=1e-9)
    nov = mem.novelty(queries).numpy()
    np.testing.assert_allclose(nov, ref.min(1), rtol=1e-6, atol=1e-6)
    assert nov[4] == 0 and nov[5] == 0  # stored items are at distance exactly 0
    if metric == "cosine":
        assert nov[1] == pytest.approx(0, abs=1e-6)  # scale-invariant


@pytest.mark.parametrize("metric", ["euclidean", "l1", "cosine", "hamming"])
def test_metrics_on_binary_codes(metric):
    rng = np.random.default_rng(2)
    stored, queries = rng.random((5, 130)) < 0.5, rng.random((3, 130)) < 0.5
    mem = StoredMemory(metric=metric)
    mem.learn(stored)
    np.testing.assert_allclose(mem.distances(queries), naive(queries, stored, metric),
                               rtol=1e-9, atol=1e-9)
    assert mem.novelty(stored[1]) == 0


def test_auto_metric_and_sizes():
    pix = StoredMemory()
    assert pix.size_bits() == 0
    pix.learn(np.zeros((3, 726), np.uint8))
    assert pix.resolved_metric == "euclidean" and pix.size_bits() == 3 * 726 * 8
    codes = StoredMemory()
    codes.learn(torch.zeros(25, 32000, dtype=torch.bool))
    assert codes.size_bits() == 25 * 32000 and codes.n_learned == 25
    assert codes.items().dtype == np.uint64 and codes.items().shape == (25, 500)
    codes.reset()
    assert codes.n_learned == 0 and codes.size_bits() == 0


def test_stored_memory_bad_input():
    with pytest.raises(ValueError, match=r"^metric='cos' is invalid: must be one of"):
        StoredMemory(metric="cos")
    mem = StoredMemory()
    with pytest.raises(ValueError, match=r"^n_learned=0 is invalid: must be >= 1"):
        mem.novelty(torch.zeros(2, 10, dtype=torch.bool))
    mem.learn(torch.zeros(2, 10, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"^codes\.shape=\(2, 11\) is invalid"):
        mem.novelty(torch.zeros(2, 11, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"^codes\.dtype='float32' is invalid: must be bool"):
        mem.learn(np.zeros((1, 10), np.float32))
    with pytest.raises(ValueError, match=r"^codes\.dtype='float32' is invalid: must be bool"):
        StoredMemory(metric="hamming").learn(np.zeros((1, 10), np.float32))
    pix = StoredMemory()
    pix.learn(np.zeros((1, 10), np.float32))
    with pytest.raises(ValueError, match=r"^codes=.* is invalid: must be finite"):
        pix.novelty(np.full((1, 10), np.nan))
    with pytest.raises(ValueError, match=r"^codes\.dtype='bool' is invalid"):
        pix.learn(np.zeros((1, 10), bool))


def test_mbon_learned_view_and_depression():
    rng = np.random.default_rng(3)
    views = rng.random((5, 400)) < 0.1
    mbon = MBON(400)
    mbon.learn(torch.from_numpy(views))
    assert (mbon.novelty(views) == 0).all() and mbon.n_learned == 5
    probe = rng.random((50, 400)) < 0.1
    fresh = (probe & ~views.any(0)).sum(1)  # active KCs never seen in training
    np.testing.assert_array_equal(mbon.novelty(probe).numpy(), fresh)
    assert mbon.size_bits() == 400
    mbon.reset()
    assert mbon.n_learned == 0 and (mbon.weights == 1).all()


def test_mbon_partial_rate():
    rng = np.random.default_rng(4)
    views = rng.random((6, 300)) < 0.3
    mbon = MBON(300, learning_rate=0.25)
    for v in views:  # one view at a time equals a batch
        mbon.learn(v)
    batch = MBON(300, learning_rate=0.25)
    batch.learn(views)
    expected = 0.75 ** views.sum(0)
    np.testing.assert_allclose(mbon.weights.numpy(), expected, rtol=1e-6)
    np.testing.assert_allclose(batch.weights.numpy(), expected, rtol=1e-6)
    probe = rng.random((4, 300)) < 0.3
    np.testing.assert_allclose(mbon.novelty(probe).numpy(), probe @ expected, rtol=1e-5)
    assert mbon.size_bits() == 32 * 300


@pytest.mark.parametrize("n_kc,kappa,m", [(2000, 0.05, 10), (1000, 0.2, 3)])
def test_mbon_mean_novelty_of_random_views(n_kc, kappa, m):
    """E[d] = N·κ·(1 − κ)^m for i.i.d. Bernoulli(κ) views, averaged over 60 learned sets."""
    rng = np.random.default_rng(5)
    means = []
    for _ in range(60):
        mbon = MBON(n_kc)
        mbon.learn(rng.random((m, n_kc)) < kappa)
        means.append(mbon.novelty(rng.random((20, n_kc)) < kappa).mean().item())
    se = np.std(means, ddof=1) / math.sqrt(len(means))
    assert abs(np.mean(means) - theory.mbon_mean_novelty(m, n_kc, kappa)) < 3 * se


def _fraction_familiar(draw, n_kc, m, n_sets, n_probes):
    """Mean and standard error (between learned sets) of P(novelty == 0) for fresh probes."""
    per_set = []
    for _ in range(n_sets):
        mbon = MBON(n_kc)
        mbon.learn(draw(m))
        per_set.append((mbon.novelty(draw(n_probes)) == 0).float().mean().item())
    return float(np.mean(per_set)), float(np.std(per_set, ddof=1) / math.sqrt(n_sets))


# p_err ≈ 0.010, 0.039 and 0.11: measurable with 4000 probes each
POINTS = [(330, 0.05, 25), (500, 0.05, 40), (100, 0.2, 10)]


@pytest.mark.parametrize("n_kc,kappa,m", POINTS)
def test_capacity_formula_empirically(n_kc, kappa, m):
    """The formula's model: each KC active independently with probability κ (Bernoulli codes).

    The learned set varies a lot between draws (the count of never-active KCs has sd ≈ 8 at
    N = 330), so the standard error is taken between 200 learned sets × 20 probes.
    """
    rng = np.random.default_rng(6)
    mean, se = _fraction_familiar(lambda b: rng.random((b, n_kc)) < kappa, n_kc, m, 200, 20)
    assert abs(mean - theory.p_err(m, n_kc, kappa)) < 3 * se


@pytest.mark.parametrize("n_kc,kappa,m", POINTS)
def test_fixed_k_capacity_empirically(n_kc, kappa, m):
    """Ideal k-WTA codes (uniform random k-subsets) follow the exact fixed-k formula instead."""
    rng = np.random.default_rng(7)
    k = round(kappa * n_kc)

    def draw(b):
        codes = np.zeros((b, n_kc), bool)
        idx = np.argpartition(rng.random((b, n_kc)), k, axis=1)[:, :k]
        np.put_along_axis(codes, idx, True, axis=1)
        return codes

    mean, se = _fraction_familiar(draw, n_kc, m, 200, 20)
    assert abs(mean - theory.p_err_fixed_k(m, n_kc, k)) < 3 * se


@pytest.mark.parametrize("rate", [0.0, 1.5, -0.1, float("nan")])
def test_mbon_bad_rate(rate):
    with pytest.raises(ValueError, match=r"^learning_rate=.* is invalid: must be"):
        MBON(10, learning_rate=rate)


def test_mbon_bad_input():
    with pytest.raises(ValueError, match=r"^n_kc=0 is invalid"):
        MBON(0)
    mbon = MBON(10)
    with pytest.raises(ValueError, match=r"^n_learned=0 is invalid: must be >= 1"):
        mbon.novelty(torch.zeros(1, 10, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"^codes\.dtype='float32' is invalid: must be bool"):
        mbon.learn(torch.zeros(1, 10))
    with pytest.raises(ValueError, match=r"^codes\.shape=\(1, 9\) is invalid"):
        mbon.learn(torch.zeros(1, 9, dtype=torch.bool))


# --- compressed stored memory and saved state ----------------------------------------------------
@pytest.mark.parametrize("codec", ["exact_k", "golomb", "index_list"])
def test_compressed_memory_gives_identical_novelties(codec):
    from mbnav.models import FlyHash

    rng = np.random.default_rng(11)
    enc = FlyHash(726, 2000, kappa=0.05, seed=3)
    views = rng.integers(0, 256, (25, 726), dtype=np.uint8)
    probes = np.concatenate([views[:3], rng.integers(0, 256, (40, 726), dtype=np.uint8)])
    plain, packed = StoredMemory(), StoredMemory(codec=codec)
    for mem in (plain, packed):
        mem.learn(enc(views[:10]))
        mem.learn(enc(views[10:]))          # learning appends to the compressed store too
    assert packed.compressed and packed.n_learned == 25 and plain.size_bits() == 25 * 2000
    np.testing.assert_array_equal(packed.items(), plain.items())   # decoded from the bytes
    q = enc(probes)
    np.testing.assert_array_equal(packed.novelty(q).numpy(), plain.novelty(q).numpy())
    np.testing.assert_array_equal(packed.distances(q), plain.distances(q))
    bits = packed.compressed_bits()
    assert bits == 8 * packed.store.numel() and plain.compressed_bits() is None
    if codec == "exact_k":                   # 25 hashes near the bound 25·N·H(κ)
        assert bits < 1.2 * 25 * 2000 * theory.entropy(0.05)


def test_compressed_memory_bad_input():
    with pytest.raises(ValueError, match=r"^codec='zip' is invalid: must be one of none, "):
        StoredMemory(codec="zip")
    with pytest.raises(ValueError, match=r"^codec='exact_k' is invalid: must be none for "
                                         r"non-binary"):
        StoredMemory(codec="exact_k").learn(np.zeros((1, 10), np.uint8))
    from mbnav.models import MushroomBody, PerfectMemory
    with pytest.raises(ValueError, match=r"^readout\.codec='golomb' is invalid"):
        MushroomBody(PerfectMemory(20), StoredMemory(codec="golomb"))


def _saved_and_loaded(module, fresh):
    import io

    buf = io.BytesIO()
    torch.save(module.state_dict(), buf)
    buf.seek(0)
    fresh.load_state_dict(torch.load(buf, weights_only=True))
    return fresh


@pytest.mark.parametrize("codec,kind", [("none", "binary"), ("exact_k", "binary"),
                                        ("golomb", "binary"), ("none", "pixels")])
def test_stored_memory_state_dict_round_trip(codec, kind):
    rng = np.random.default_rng(12)
    make = (lambda b: rng.random((b, 300)) < 0.1) if kind == "binary" else (
        lambda b: rng.integers(0, 256, (b, 300)).astype(np.uint8))
    mem = StoredMemory(codec=codec)
    mem.learn(make(7))
    state = mem.state_dict()
    assert set(state) == {"store", "offsets", "width"} and state["store"].numel() > 0
    loaded = _saved_and_loaded(mem, StoredMemory(codec=codec))
    assert loaded.n_learned == 7 and loaded.n == 300 and loaded.binary == (kind == "binary")
    q = make(20)
    np.testing.assert_array_equal(loaded.novelty(q).numpy(), mem.novelty(q).numpy())
    assert loaded.size_bits() == mem.size_bits()
    assert loaded.compressed_bits() == mem.compressed_bits()
    loaded.learn(make(2))                    # and it goes on learning
    assert loaded.n_learned == 9


def test_compressed_state_needs_a_codec():
    mem = StoredMemory(codec="exact_k")
    mem.learn(np.eye(10, dtype=bool))
    with pytest.raises(ValueError, match=r"^codec='none' is invalid: must be the codec"):
        _saved_and_loaded(mem, StoredMemory())


@pytest.mark.parametrize("rate", [1.0, 0.3])
def test_mbon_state_dict_round_trip(rate):
    rng = np.random.default_rng(13)
    mbon = MBON(500, learning_rate=rate)
    mbon.learn(rng.random((6, 500)) < 0.1)
    assert set(mbon.state_dict()) == {"weights", "learned"}
    loaded = _saved_and_loaded(mbon, MBON(500, learning_rate=rate))
    assert loaded.n_learned == 6
    q = rng.random((10, 500)) < 0.1
    np.testing.assert_array_equal(loaded.novelty(q).numpy(), mbon.novelty(q).numpy())
    loaded.reset()
    assert loaded.n_learned == 0 and int(loaded.state_dict()["learned"]) == 0
