"""Hash codecs: exact round trips, sizes against the entropy bound, and bad input."""

import numpy as np
import pytest
import torch

from mbnav import theory
from mbnav.models import LSH, FlyHash
from mbnav.models import entropy_coding as ec
from mbnav.models.codecs import (
    CODECS,
    INVERTED,
    PACKED,
    check_codec_name,
    log2_binomial,
    make_codec,
)

NAMES = list(CODECS)


def random_codes(rng, count, n, kind):
    """(count, n) bool: 'k' = uniform k then a random k-subset (k = 0, 1, n−1, n included),
    'sparse'/'dense' = Bernoulli(0.05 / 0.5) bits."""
    if kind == "sparse":
        return rng.random((count, n)) < 0.05
    if kind == "dense":
        return rng.random((count, n)) < 0.5
    ks = rng.integers(0, n + 1, count)
    ks[:4] = [0, 1, n - 1, n]
    codes = np.arange(n)[None, :] < ks[:, None]
    return rng.permuted(codes, axis=1, out=codes)


def roundtrip(name, codes):
    codec = make_codec(name, codes.shape[1])
    for code in codes:
        data = codec.encode(code)
        np.testing.assert_array_equal(codec.decode(data), code)


@pytest.mark.parametrize("name", NAMES)
def test_roundtrip_10000_small(name):
    rng = np.random.default_rng(1)
    for kind, count in (("k", 4000), ("sparse", 3000), ("dense", 3000)):
        n = int(rng.integers(1, 300))
        roundtrip(name, random_codes(rng, count, max(n, 4), kind))


@pytest.mark.parametrize("name", NAMES)
def test_roundtrip_mixed_widths(name):
    rng = np.random.default_rng(2)
    for n in list(range(1, 70)) + [127, 128, 129, 1000]:
        roundtrip(name, random_codes(rng, 12, n, "k"))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("kind", ["k", "sparse", "dense"])
def test_roundtrip_large(name, kind):
    roundtrip(name, random_codes(np.random.default_rng(3), 8, 32000, kind))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["exact_k", "golomb"])
@pytest.mark.parametrize("kind", ["k", "sparse", "dense"])
def test_roundtrip_10000_at_32000(name, kind):
    rng = np.random.default_rng(4)
    for _ in range(10):
        roundtrip(name, random_codes(rng, 1000, 32000, kind))


def test_real_hashes_roundtrip():
    rng = np.random.default_rng(5)
    views = rng.integers(0, 256, (6, 726), dtype=np.uint8)
    for enc in (FlyHash(726, 4000, kappa=0.05, seed=0), LSH(726, 4000, seed=0)):
        codes = enc(views).numpy()
        for name in NAMES:
            codec = make_codec(name, 4000)
            for code in codes:
                assert (codec.decode(codec.encode(torch.from_numpy(code))) == code).all()


def kwta_codes(rng, count, n, k):
    codes = np.broadcast_to(np.arange(n) < k, (count, n)).copy()
    return rng.permuted(codes, axis=1, out=codes)


@pytest.mark.parametrize("kappa", [0.05, 0.1])
def test_sizes_at_the_bound(kappa):
    n = 32000
    k = round(kappa * n)
    bound = n * theory.entropy(kappa)
    codes = kwta_codes(np.random.default_rng(6), 5, n, k)
    exact = np.array([make_codec("exact_k", n).bits(c) for c in codes])
    golomb = np.array([make_codec("golomb", n).bits(c) for c in codes])
    header = 8 * (1 + 3 + 2 + 4)
    assert (exact <= bound * 1.01).all(), exact / bound
    assert (exact <= np.ceil(log2_binomial(n, k)) + 32 + header).all()
    assert (golomb <= bound * 1.03).all(), golomb / bound
    assert make_codec("index_list", n).bits(codes[0]) == 16 * k + header


@pytest.mark.parametrize("name", ["exact_k", "golomb"])
def test_dense_codes_fall_back_to_packed_bits(name):
    rng = np.random.default_rng(7)
    n = 8000
    codec = make_codec(name, n)
    for code in (rng.random(n) < 0.5, kwta_codes(rng, 1, n, n // 2)[0]):
        data = codec.encode(code)
        assert data[0] & PACKED
        assert len(data) <= n // 8 + 10          # about n bits: never expanded
    sparse = codec.encode(kwta_codes(rng, 1, n, 400)[0])
    assert not sparse[0] & PACKED


def test_golomb_codes_dense_codes_by_their_zeros():
    code = np.ones(5000, dtype=bool)
    code[[7, 4000]] = False
    data = make_codec("golomb", 5000).encode(code)
    assert data[0] & INVERTED and len(data) < 20


def test_index_list_width():
    assert make_codec("index_list", 65536).dtype.itemsize == 2
    codec = make_codec("index_list", 70000)
    code = np.zeros(70000, dtype=bool)
    code[[0, 65536, 69999]] = True
    assert codec.dtype.itemsize == 4 and (codec.decode(codec.encode(code)) == code).all()


def test_compiled_and_plain_python_agree():
    if not hasattr(ec._encode_exact_k, "py_func"):
        pytest.skip("numba not installed: the plain-Python kernels are the only ones")
    rng = np.random.default_rng(8)
    for n, k in ((300, 15), (300, 150), (1000, 1), (1000, 999)):
        code = kwta_codes(rng, 1, n, k)[0]
        recip = ec.reciprocals(n)
        fast = ec._encode_exact_k(code, k, recip)
        slow = ec._encode_exact_k.py_func(code, k, recip)
        np.testing.assert_array_equal(fast, slow)
        bits, _ = ec._decode_exact_k.py_func(slow, n, k, recip)
        np.testing.assert_array_equal(bits, code)


# --- bad input ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_wrong_code(name):
    codec = make_codec(name, 100)
    with pytest.raises(ValueError, match=r"code\.shape=\(99,\) is invalid: must be \(100,\)"):
        codec.encode(np.zeros(99, dtype=bool))
    with pytest.raises(ValueError, match=r"code\.dtype='uint8'"):
        codec.encode(np.zeros(100, dtype=np.uint8))
    fixed = make_codec(name, 100, k=5)
    with pytest.raises(ValueError, match=r"code\.sum\(\)=6 is invalid: must be 5, the codec's k"):
        fixed.encode(np.arange(100) < 6)
    data = codec.encode(np.arange(100) < 6)
    with pytest.raises(ValueError, match=r"k \(in data\)=6 is invalid: must be 5"):
        fixed.decode(data)
    with pytest.raises(ValueError, match=r"n \(in data\)=100 is invalid: must be 101"):
        make_codec(name, 101).decode(data)


@pytest.mark.parametrize("name", NAMES)
def test_truncation_and_corruption_never_decode_wrong(name):
    rng = np.random.default_rng(9)
    codec = make_codec(name, 200)
    for code in (kwta_codes(rng, 1, 200, 10)[0], rng.random(200) < 0.5):
        data = codec.encode(code)
        for cut in range(len(data)):
            with pytest.raises(ValueError, match="invalid"):
                codec.decode(data[:cut])
        for bit in range(8 * len(data)):     # every single-bit flip
            bad = bytearray(data)
            bad[bit // 8] ^= 1 << (bit % 8)
            with pytest.raises(ValueError, match="invalid"):
                codec.decode(bytes(bad))
        with pytest.raises(ValueError, match="invalid"):
            codec.decode(data + b"\x00")


def test_other_codecs_bytes_are_rejected():
    code = np.arange(50) < 3
    data = make_codec("golomb", 50).encode(code)
    with pytest.raises(ValueError, match=r"data\[0\]=.* must be a exact_k header, not one of "
                                         r"golomb"):
        make_codec("exact_k", 50).decode(data)
    with pytest.raises(ValueError, match=r"type\(data\)='str'"):
        make_codec("exact_k", 50).decode("abc")


def test_unknown_codec_name():
    with pytest.raises(ValueError, match=r"codec='zip' is invalid: must be one of none, "
                                         r"index_list, exact_k, golomb"):
        check_codec_name("zip")
    with pytest.raises(ValueError, match="codec='none'"):
        make_codec("none", 10)


# --- where the measured sizes are reported -----------------------------------------------------
def test_tables_gain_measured_compressed_columns():
    from mbnav import measure

    t = measure.model_size_table(n_kcs=[32000], kappa=0.05).set_index("model")
    col = "item bits (measured compressed, exact_k)"
    fh = t.loc["FlyHash κ=0.05"]
    assert fh["item entropy bound"] < fh[col] <= 1.01 * fh["item entropy bound"]
    assert t.loc["LSH", col] == 32000 + 80                     # packed bits + header
    assert np.isnan(t.loc["PerfectMemory", col])
    assert t.loc["LSH", "memory bits (25 items, measured compressed)"] == 25 * (32000 + 80)
    ops = measure.operation_table(n_kcs=[1000], kappa=0.1).set_index("model")
    per_item = ops.loc["FlyHash κ=0.1", "evaluating: stored bits per item (measured compressed, "
                                        "exact_k)"]
    assert 1000 * theory.entropy(0.1) < per_item < 1000
    assert "item bits (measured compressed, exact_k)" not in measure.model_size_table(codec=None)


def test_summary_prints_compressed_bits_beside_the_bound():
    from mbnav import results

    rows = [{"success": True, "final_distance": 0.1, "mean_deviation": 0.1, "n_collisions": 0,
             "memory_bits": 200000, "entropy_bound_bits": 93799.1, "weights_bits": 1,
             "time_per_step_s": 0.01, "memory_compressed_bits": c} for c in (95512, 95544)]
    s = results.summarize(rows, lambda k, n: (0.0, 1.0))
    s["params"] = {"readout.codec": "exact_k"}
    text = results.format_summary(s, "t")
    assert "200,000 bits measured, 95,528 bits compressed (exact_k), 93,799 bits entropy" in text
    for r in rows:
        r["memory_compressed_bits"] = None
    s = results.summarize(rows, lambda k, n: (0.0, 1.0))
    assert s["memory_compressed_bits"] is None and "compressed" not in results.format_summary(
        s, "t")


def test_codec_from_the_config():
    from hydra import compose, initialize_config_dir

    from mbnav.experiment import CONF_DIR, build_model

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        good = compose("config", overrides=["encoder=flyhash", "readout.codec=exact_k"])
        bad = compose("config", overrides=["encoder=flyhash", "readout.codec=zip"])
        default = compose("config", overrides=["encoder=flyhash"])
    assert build_model(good, 726, 0).readout.codec == "exact_k"
    assert build_model(default, 726, 0).readout.codec == "none"
    with pytest.raises(ValueError, match=r"^readout\.codec='zip' is invalid: must be one of "):
        build_model(bad, 726, 0)
