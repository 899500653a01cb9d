"""The compiled closed-loop paths give the same bits as the plain path and a naive reference.

The closed loop's MB step (``MushroomBody.novelty`` of a FlyHash + Hamming stored memory on a few
uint8 views) is one fused call from pixels to packed codes and novelties; ``fast_path=False``
keeps the plain path (encoder, then readout), which every test here compares it with.

Naive reference, as the paper's method reads: a dense float64 weight matrix product, a full sort
for k-WTA (ties to the higher priority), Hamming distance as the count of differing bits of
unpacked codes, Euclidean distance on the pixels.
"""

import numpy as np
import pytest
import torch

from mbnav.experiment import CONF_DIR, build_model
from mbnav.models import LSH, FlyHash, MushroomBody, PerfectMemory, StoredMemory
from mbnav.models.distances import hamming_packed, pack_bits

N_PN = 726


def naive_codes(enc, x: np.ndarray) -> np.ndarray:
    if isinstance(enc, PerfectMemory):
        return x.astype(np.float32)
    a = x.astype(np.float64) @ enc.to_dense().double().numpy().T  # (B, N_KC), exact integers
    if isinstance(enc, LSH):
        return (x.astype(np.float32) @ enc.to_dense().numpy().T) > 0
    out = np.zeros(a.shape, bool)
    prio = enc.priority.numpy()
    for b in range(a.shape[0]):
        order = np.lexsort((prio, a[b]))  # ascending by (a, priority): the last k win
        out[b, order[-enc.k:]] = True
    return out


def naive_novelty(stored: np.ndarray, q: np.ndarray) -> np.ndarray:
    if q.dtype == np.bool_:
        d = (q[:, None, :] != stored[None, :, :]).sum(axis=2)
    else:
        diff = q[:, None, :].astype(np.float64) - stored[None, :, :].astype(np.float64)
        d = np.sqrt((diff * diff).sum(axis=2))
    return d.min(axis=1).astype(np.float32)


ENCODERS = {
    "flyhash k=0.05": lambda n: FlyHash(N_PN, n, kappa=0.05, seed=11),
    "flyhash k=0.1": lambda n: FlyHash(N_PN, n, kappa=0.1, seed=12),
    "flyhash k=0.5": lambda n: FlyHash(N_PN, n, kappa=0.5, seed=13),
    "lsh": lambda n: LSH(N_PN, n, seed=14),
    "perfect memory": lambda n: PerfectMemory(N_PN),
}


def _inputs(seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    smooth = np.clip(np.cumsum(rng.integers(-6, 7, (2, N_PN)), axis=1) + 128, 0, 255)
    return [rng.integers(0, 256, (2, N_PN), dtype=np.uint8),        # the closed loop's pair
            rng.integers(0, 256, (1, N_PN), dtype=np.uint8),
            rng.integers(0, 256, (3, N_PN), dtype=np.uint8),        # a pair and an odd one
            rng.integers(0, 4, (5, N_PN), dtype=np.uint8),          # many ties
            smooth.astype(np.uint8),                                # view-like rows
            np.zeros((2, N_PN), np.uint8),                          # everything tied at 0
            np.full((2, N_PN), 255, np.uint8)]


@pytest.mark.parametrize("name, n_kc", [(name, 2000) for name in ENCODERS]
                         + [("flyhash k=0.05", 32000)])   # the closed loop's size
def test_codes_and_novelties_are_bit_identical(name, n_kc):
    enc = ENCODERS[name](n_kc)
    rng = np.random.default_rng(n_kc)
    stored = rng.integers(0, 256, (25, N_PN), dtype=np.uint8)
    mb, plain = MushroomBody(enc, StoredMemory()), MushroomBody(enc, StoredMemory(), False)
    mb.learn(stored)
    plain.learn(stored)
    stored_codes = naive_codes(enc, stored)
    for x in _inputs(n_kc):
        codes = enc(x).numpy()
        expected = naive_codes(enc, x)
        np.testing.assert_array_equal(codes, expected)
        if isinstance(enc, FlyHash):  # the plain (embedding-bag + numpy k-WTA) path too
            np.testing.assert_array_equal(enc.reference_codes(x), expected)
            assert (codes.sum(axis=1) == enc.k).all()
            packed, fused = enc.packed_novelty(x, mb.readout.items())  # the fused call
            np.testing.assert_array_equal(packed, pack_bits(expected))
            np.testing.assert_array_equal(fused, naive_novelty(stored_codes, expected))
        d = mb.novelty(x).numpy()
        np.testing.assert_array_equal(d, naive_novelty(stored_codes, expected))
        np.testing.assert_array_equal(plain.novelty(x).numpy(), d)
        assert mb.novelty(x).dtype == plain.novelty(x).dtype == torch.float32
        np.testing.assert_array_equal(mb.novelty(torch.from_numpy(x[0])).numpy(), d[0])
        assert mb.novelty(x[0]).shape == plain.novelty(x[0]).shape == ()


def test_fused_kernel_agrees_with_the_plain_path_on_many_random_inputs():
    """Many random pairs at three κ and fan-ins, including fan-ins far above the pixel packing
    limits of earlier kernels."""
    rng = np.random.default_rng(5)
    for kappa, fan_in in ((0.05, 10.0), (0.1, 3.0), (0.5, 300.0)):
        enc = FlyHash(N_PN, 3000, kappa=kappa, fan_in=fan_in, seed=int(fan_in))
        stored = rng.integers(0, 256, (25, N_PN), dtype=np.uint8)
        stored_packed = pack_bits(enc.reference_codes(stored))
        for _ in range(20):
            x = rng.integers(0, rng.integers(1, 257), (2, N_PN), dtype=np.uint8)
            reference = enc.reference_codes(x)
            np.testing.assert_array_equal(enc(x).numpy(), reference)
            packed, d = enc.packed_novelty(x, stored_packed)
            np.testing.assert_array_equal(packed, pack_bits(reference))
            np.testing.assert_array_equal(
                d, hamming_packed(pack_bits(reference), stored_packed).min(axis=1))
            np.testing.assert_array_equal(enc.projection.integer_sums(x),
                                          enc.activations(x.astype(np.float32)).numpy())


def test_packed_hamming_equals_counting_unpacked_bits():
    rng = np.random.default_rng(3)
    for n in (1, 63, 64, 65, 32000):
        q, m = rng.random((3, n)) < 0.3, rng.random((7, n)) < 0.5
        expected = (q[:, None, :] != m[None, :, :]).sum(axis=2).astype(np.float64)
        np.testing.assert_array_equal(hamming_packed(pack_bits(q), pack_bits(m)), expected)


def _pair(seed: int, n: int = 2) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (n, N_PN), dtype=np.uint8)


@pytest.mark.parametrize("readout", [
    lambda: StoredMemory(), lambda: StoredMemory(metric="hamming"),
    lambda: StoredMemory(codec="exact_k"), lambda: StoredMemory(metric="l1"),
    lambda: StoredMemory(metric="cosine")])
def test_fused_novelty_equals_the_plain_path_for_every_stored_memory(readout):
    """Hamming memories (with or without a codec) take the fused call; other metrics fall back
    to the plain path; every one agrees with ``fast_path=False``, through learn and reset."""
    enc = FlyHash(N_PN, 2000, kappa=0.05, seed=3)
    fast, plain = MushroomBody(enc, readout()), MushroomBody(enc, readout(), fast_path=False)
    hamming = fast.readout.metric in ("auto", "hamming")
    for mb in (fast, plain):
        with pytest.raises(ValueError):
            mb.novelty(_pair(0))
    for step in range(3):  # novelty after each learn sees the newly stored codes
        for mb in (fast, plain):
            mb.learn(_pair(step, 5))
        assert (fast.fused_novelty(_pair(9)) is not None) == hamming
        for x in (_pair(9), _pair(step, 5), _pair(10, 1), _pair(11, 12)):  # 12: plain path
            np.testing.assert_array_equal(fast.novelty(x).numpy(), plain.novelty(x).numpy())
    for mb in (fast, plain):
        mb.reset()
        with pytest.raises(ValueError):
            mb.novelty(_pair(0))


def test_fused_novelty_after_loading_a_state_dict():
    enc = FlyHash(N_PN, 2000, kappa=0.1, seed=4)
    src, dst = MushroomBody(enc, StoredMemory()), MushroomBody(enc, StoredMemory())
    src.learn(_pair(1, 6))
    dst.learn(_pair(2, 3))
    dst.novelty(_pair(3))  # caches the old store
    dst.load_state_dict(src.state_dict())
    np.testing.assert_array_equal(dst.novelty(_pair(3)).numpy(), src.novelty(_pair(3)).numpy())
    plain = MushroomBody(enc, StoredMemory(), fast_path=False)
    plain.load_state_dict(src.state_dict())
    np.testing.assert_array_equal(dst.novelty(_pair(3)).numpy(), plain.novelty(_pair(3)).numpy())


def test_the_app_model_takes_the_fused_path_for_the_left_right_pair():
    """``build_model`` of the default config (FlyHash, stored memory), as the closed loop calls it
    (``novelty`` of a uint8 (2, N_PN) batch): the fused call serves it."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=["encoder.n_kc=2000"])
    model = build_model(cfg, n_pn=N_PN, seed=0)
    model.learn(_pair(1, 25))
    assert model.fast_path and model.fused_novelty(_pair(2)) is not None
    plain = MushroomBody(model.encoder, StoredMemory(), fast_path=False)
    plain.learn(_pair(1, 25))
    np.testing.assert_array_equal(model.novelty(_pair(2)).numpy(), plain.novelty(_pair(2)).numpy())


def test_fused_path_survives_pickling_and_deep_copies():
    """Workers receive models pickled; the kernel's scratch and lock are rebuilt, not shipped."""
    import copy
    import pickle

    mb = MushroomBody(FlyHash(N_PN, 2000, kappa=0.05, seed=6), StoredMemory())
    mb.learn(_pair(1, 4))
    d = mb.novelty(_pair(2)).numpy()
    for other in (pickle.loads(pickle.dumps(mb)), copy.deepcopy(mb)):
        assert other.fused_novelty(_pair(2)) is not None
        np.testing.assert_array_equal(other.novelty(_pair(2)).numpy(), d)


def test_more_than_2_to_the_15_pixels_take_the_embedding_bag():
    """The compiled kernels index pixels in 15 bits; wider inputs fall back, same results."""
    n_pn = 2**15 + 3
    enc = FlyHash(n_pn, 300, kappa=0.1, fan_in=20.0, seed=7)
    x = np.random.default_rng(0).integers(0, 256, (2, n_pn), dtype=np.uint8)
    assert enc.projection.codes(x, enc.k, enc.priority.numpy()) is None
    mb = MushroomBody(enc, StoredMemory())
    mb.learn(x[:1])
    assert mb.fused_novelty(x) is None
    np.testing.assert_array_equal(enc(x).numpy(), naive_codes(enc, x))
    np.testing.assert_array_equal(mb.novelty(x).numpy(),
                                  naive_novelty(naive_codes(enc, x[:1]), naive_codes(enc, x)))


def test_codes_of_another_width_in_the_memory_are_refused_on_both_paths():
    enc = FlyHash(N_PN, 2000, kappa=0.05, seed=8)
    for fast_path in (True, False):
        mb = MushroomBody(enc, StoredMemory(), fast_path=fast_path)
        mb.readout.learn(np.random.default_rng(0).random((3, 1990)) < 0.05)  # same word count
        assert mb.fused_novelty(_pair(1)) is None
        with pytest.raises(ValueError, match="codes.shape"):
            mb.novelty(_pair(1))
