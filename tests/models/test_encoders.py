"""FlyHash, LSH and PerfectMemory: code statistics, determinism, input handling, bad input."""

import hashlib
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import torch

from mbnav.models import LSH, FlyHash, PerfectMemory, kwta


def images(n, n_pn=726, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (n, n_pn), dtype=np.uint8)


@pytest.mark.parametrize("n_kc,kappa", [(330, 0.05), (1000, 0.1), (2000, 0.5), (64, 0.02)])
def test_flyhash_exactly_k_ones(n_kc, kappa):
    enc = FlyHash(726, n_kc, kappa=kappa, seed=1)
    x = images(50)
    x[:5] = 7  # constant images: every KC with the same fan-in ties
    x[5:10] = 0  # all-zero images: every activation ties at 0
    k = round(kappa * n_kc)
    for codes in (enc(x), enc(x.astype(np.float64) / 255.0), enc(torch.from_numpy(x))):
        assert codes.dtype == torch.bool and codes.shape == (50, n_kc)
        assert (codes.sum(1) == k).all()


def naive_kwta(a, k, priority):
    """Reference: sort KCs by (activation, priority), both descending; the first k win."""
    out = np.zeros(a.shape, bool)
    for r, row in enumerate(a):
        order = sorted(range(len(row)), key=lambda j: (-row[j], -priority[j]))
        out[r, order[:k]] = True
    return out


def test_kwta_tie_break_matches_reference():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 6, (40, 300)).astype(np.float32)  # heavy ties at the k-th value
    prio = rng.permutation(300)
    for k in (1, 15, 150, 299, 300):
        ref = naive_kwta(a, k, prio)
        np.testing.assert_array_equal(kwta(a, k, prio), ref)
        np.testing.assert_array_equal(kwta(a, k, prio, integer=True), ref)  # int-key fast path


def test_flyhash_tie_break_uses_the_priority():
    enc = FlyHash(726, 500, kappa=0.1, seed=2)
    x = np.full(726, 9, np.uint8)  # a_j = 9·fan_in_j: ties among equal fan-ins
    a = enc.activations(x).numpy()
    expected = naive_kwta(a, enc.k, enc.priority.numpy())[0]
    np.testing.assert_array_equal(enc(x).numpy(), expected)


def test_flyhash_codes_do_not_depend_on_the_batch():
    """Small uint8 batches take the compiled kernel (two images per pass), larger ones the
    embedding bag."""
    enc = FlyHash(726, 5000, kappa=0.05, seed=6)
    x = images(12, seed=6)
    big = enc(x)
    for b in range(12):
        assert torch.equal(enc(x[b]), big[b])
    assert torch.equal(enc(x[:2]), big[:2]) and torch.equal(enc(x[3:7]), big[3:7])
    assert torch.equal(enc(x[4:7]), big[4:7])                      # odd batch: a pair + one
    assert torch.equal(enc.activations(x[:2]), enc.activations(x.astype(np.float32))[:2])


@pytest.mark.parametrize("fan_in", [10.0, 200.0, 726.0])   # 726: every PN feeds every KC
def test_packed_sums_are_exact_at_the_largest_pixels(fan_in):
    """All-255 images give the largest partial sums; the two-images-per-pass kernel and the
    embedding bag both give a = W·x exactly."""
    enc = FlyHash(726, 3000, kappa=0.1, fan_in=fan_in, seed=2)
    x = np.full((2, 726), 255, np.uint8)
    x[1, ::2] = 254
    w = enc.to_dense()
    expected = torch.from_numpy(x).float() @ w.T
    torch.testing.assert_close(enc.activations(x), expected, rtol=0, atol=0)
    packed = enc.projection.integer_sums(x)
    np.testing.assert_array_equal(packed, expected.numpy().astype(np.int32))


def test_flyhash_activations_equal_dense_product():
    enc = FlyHash(726, 800, seed=3)
    x = images(4, seed=3)
    w = enc.to_dense()
    assert w.shape == (800, 726) and set(torch.unique(w).tolist()) <= {0.0, 1.0}
    torch.testing.assert_close(enc.activations(x), torch.from_numpy(x).float() @ w.T,
                               rtol=0, atol=0)


@pytest.mark.parametrize("n_pn,n_kc,fan_in", [(726, 32000, 10.0), (100, 500, 3.5), (50, 40, 50)])
def test_flyhash_density_within_binomial_bound(n_pn, n_kc, fan_in):
    enc = FlyHash(n_pn, n_kc, kappa=0.1, fan_in=fan_in, seed=4)
    theta, cells = fan_in / n_pn, n_pn * n_kc
    nnz = int(enc.projection.indices.numel())
    sd = math.sqrt(cells * theta * (1 - theta))
    assert abs(nnz - cells * theta) <= 5 * sd + 1e-9
    assert enc.projection.indices.dtype in (torch.int16, torch.int32)
    fan = enc.projection.fan_in.double()
    if theta < 1:  # fan-in per KC is Binomial(n_pn, θ), not fixed
        assert fan.var().item() == pytest.approx(n_pn * theta * (1 - theta), rel=0.25)
    assert (enc.to_dense().sum(1).double() == fan).all()


def test_flyhash_columns_uniform():
    """W_ij i.i.d.: no PN is favoured (each column count ~ Binomial(n_kc, θ))."""
    enc = FlyHash(726, 32000, seed=5)
    col = np.bincount(enc.projection.indices.numpy(), minlength=726)
    mean, sd = 32000 * 10 / 726, math.sqrt(32000 * 10 / 726 * (1 - 10 / 726))
    assert abs(col.mean() - mean) < 5 * sd / math.sqrt(726)
    assert col.std() == pytest.approx(sd, rel=0.15)


def test_lsh_half_the_bits():
    enc = LSH(726, 32000, seed=0)
    assert abs(enc(images(20)).float().mean().item() - 0.5) < 0.01
    small = LSH(726, 4000, seed=1)
    x = np.random.default_rng(1).normal(size=(200, 726))
    assert abs(small(x).float().mean().item() - 0.5) < 0.01
    assert small(x).dtype == torch.bool and small.kappa == 0.5


def test_perfect_memory_is_identity_copy():
    enc = PerfectMemory(726)
    x = images(3)
    y = enc(x)
    assert y.dtype == torch.float32 and torch.equal(y, torch.from_numpy(x).float())
    y[0, 0] = -1.0
    assert x[0, 0] != -1  # never aliases the caller's array
    assert enc.binary is False and enc.kappa is None and enc.n_out == 726


@pytest.mark.parametrize("make", [lambda: FlyHash(726, 700, seed=0), lambda: LSH(726, 300),
                                  lambda: PerfectMemory(726)])
def test_input_forms_agree(make):
    enc = make()
    x = images(3, seed=9)
    ref = enc(x)
    assert torch.equal(enc(torch.from_numpy(x)), ref)
    assert torch.equal(enc(x.astype(np.float32)), ref)
    assert torch.equal(enc(x.astype(np.float64)), ref)
    one = enc(x[1])
    assert one.shape == ref.shape[1:] and torch.equal(one, ref[1])


_SCRIPT = """
import hashlib, json, numpy as np, torch
from mbnav.models import FlyHash, LSH
x = np.random.default_rng(11).integers(0, 256, (8, 726), dtype=np.uint8)
out = {}
encs = (("flyhash", FlyHash(726, 3000, kappa=0.05, seed=7)), ("lsh", LSH(726, 500, seed=7)))
for name, enc in encs:
    for key, t in list(enc.state_dict().items()) + [("codes", enc(x)), ("pair", enc(x[:2]))]:
        out[name + "." + key] = hashlib.sha256(t.numpy().tobytes()).hexdigest()
print(json.dumps(out, sort_keys=True))
"""


def test_same_seed_identical_in_two_processes():
    runs = [subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True,
                           check=True, timeout=120).stdout for _ in range(2)]
    first, second = json.loads(runs[0]), json.loads(runs[1])
    assert first == second and len(first) == 8
    here = hashlib.sha256(FlyHash(726, 3000, kappa=0.05, seed=7).projection.indices.numpy()
                          .tobytes()).hexdigest()
    assert first["flyhash.projection.indices"] == here
    other = FlyHash(726, 3000, kappa=0.05, seed=8).projection.indices.numpy().tobytes()
    assert hashlib.sha256(other).hexdigest() != here


@pytest.mark.parametrize("make,param", [
    (lambda: FlyHash(726, 0), "n_kc"),
    (lambda: FlyHash(0, 10), "n_pn"),
    (lambda: FlyHash(726, 100, kappa=0.0), "kappa"),
    (lambda: FlyHash(726, 100, kappa=1.0), "kappa"),
    (lambda: FlyHash(726, 100, kappa=-0.2), "kappa"),
    (lambda: FlyHash(726, 100, kappa=float("nan")), "kappa"),
    (lambda: FlyHash(726, 100, kappa=0.004), "kappa"),  # round(0.4) = 0 winners
    (lambda: FlyHash(726, 100, fan_in=0.5), "fan_in"),
    (lambda: FlyHash(726, 100, fan_in=727), "fan_in"),
    (lambda: FlyHash(726, 100, seed=-1), "seed"),
    (lambda: FlyHash(726, 2.5), "n_kc"),
    (lambda: LSH(726, 0), "n_kc"),
    (lambda: PerfectMemory(-3), "n_pn"),
])
def test_bad_construction(make, param):
    with pytest.raises(ValueError, match=rf"^{param}=.* is invalid: must be "):
        make()


@pytest.mark.parametrize("make", [lambda: FlyHash(726, 200, seed=0), lambda: LSH(726, 50),
                                  lambda: PerfectMemory(726)])
@pytest.mark.parametrize("x,param", [
    (np.zeros((2, 725), np.uint8), r"x\.shape"),
    (np.zeros((2, 3, 726), np.uint8), r"x\.shape"),
    (np.zeros((0, 726), np.uint8), r"x\.shape"),
    (np.zeros((2, 726), np.int64), r"x\.dtype"),
    (np.zeros((2, 726), bool), r"x\.dtype"),
    (np.full((2, 726), np.nan), "x"),
    (np.full((1, 726), np.inf, np.float32), "x"),
    ([[0] * 726], r"type\(x\)"),
])
def test_bad_input(make, x, param):
    with pytest.raises(ValueError, match=rf"^{param}=.* is invalid: must be "):
        make()(x)


def _exact_positive_reference(w: np.ndarray, x: np.ndarray) -> np.ndarray:
    """W·x > 0 exactly: each product of two float32 numbers is exact in float64, and math.fsum
    rounds their sum correctly, so it keeps the exact sum's sign (and an exact 0)."""
    w64, x64 = w.astype(np.float64), x.astype(np.float64)
    return np.array([[math.fsum((row * xb).tolist()) > 0 for row in w64] for xb in x64])


def test_lsh_exact_signs_are_the_exact_products_signs():
    """exact_signs=True gives the sign of the exact W·x on every entry, including entries that
    float32 rounding cannot decide: rows made orthogonal to an input (W·x within rounding of 0)
    and a row whose exact product is 0."""
    n_pn = 64
    enc = LSH(n_pn, 200, seed=3)  # exact_signs=True, the default
    plain = LSH(n_pn, 200, seed=3, exact_signs=False)
    x = np.random.default_rng(1).uniform(0, 255, (4, n_pn)).astype(np.float32)
    x[:, 1], x[:, 3] = x[:, 0], x[:, 2]
    w = enc.projection.weight.numpy().copy()
    for r in range(30):  # rows orthogonal to input r % 4, up to float32 rounding
        xb = x[r % 4].astype(np.float64)
        row = w[r].astype(np.float64)
        w[r] = (row - (row @ xb) / (xb @ xb) * xb).astype(np.float32)
    w[30] = 0.0
    w[30, :4] = (1.5, -1.5, 0.25, -0.25)  # x's entries 0 = 1 and 2 = 3: exactly 0
    for e in (enc, plain):  # in place: the encoder must notice that W changed
        e.projection.weight.copy_(torch.from_numpy(w))
    a = torch.from_numpy(x) @ enc.projection.weight.t()
    near = a[np.arange(30) % 4, np.arange(30)].abs()
    assert (near < 1e-2).all()  # within float32 rounding of 0
    want = _exact_positive_reference(w, x)
    got = enc(x).numpy()
    np.testing.assert_array_equal(got, want)
    assert not got[:, 30].any()
    # far from 0 the float32 signs are already exact
    far = (a.abs() > 1.0).numpy()
    np.testing.assert_array_equal(plain(x).numpy()[far], got[far])


def test_lsh_exact_signs_agree_with_float32_on_views_and_are_fenced():
    x = images(6)
    exact, plain = LSH(726, 4000, seed=2), LSH(726, 4000, seed=2, exact_signs=False)
    got, ref = exact(x), plain(x)
    assert got.dtype == torch.bool and got.shape == ref.shape
    assert (got != ref).float().mean() < 1e-3
    np.testing.assert_array_equal(got.numpy(), _exact_positive_reference(
        exact.projection.weight.numpy(), x.astype(np.float32)))
    assert "exact_signs" not in repr(exact) and "exact_signs=False" in repr(plain)
    with pytest.raises(ValueError, match=r"exact_signs='yes' is invalid: must be true or false"):
        LSH(726, 100, exact_signs="yes")
