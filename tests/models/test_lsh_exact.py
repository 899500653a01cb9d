"""LSH's exact signs by the compiled int8 path (DenseGaussianProjection.signs, kernels.lsh_signs):
bit-identical to the exact method (exact_positive) and to a correctly rounded sum, on random and
adversarial images and on real route views, whatever the BLAS threads, the column order or the
row blocks; the error bound really bounds."""

from __future__ import annotations

import math
import pickle
from fractions import Fraction

import numpy as np
import pytest
import torch

from mbnav.models import LSH, MushroomBody, StoredMemory
from mbnav.models.kernels import REL, SAFE
from mbnav.models.projections import DenseGaussianProjection, _gamma

N_PN = 726


def images(n, n_pn=N_PN, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (n, n_pn), dtype=np.uint8)


def smooth_images(n, seed=0):
    """Blurred-looking views: a random walk per image, clipped to [0, 255] (mean far from 128,
    neighbouring pixels alike, like the closed loop's 7x7-blurred fields)."""
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.integers(-6, 7, (n, N_PN)), axis=1) + rng.integers(40, 200, (n, 1))
    return np.clip(walk, 0, 255).astype(np.uint8)


def old_exact(proj: DenseGaussianProjection, x: np.ndarray) -> np.ndarray:
    """The exact method: the float32 product from the BLAS, then exact_positive's recount."""
    xt = torch.from_numpy(x.astype(np.float32))
    return proj.exact_positive(xt, xt @ proj.weight.t()).numpy()


def fsum_signs(w: np.ndarray, x: np.ndarray, rows=None) -> np.ndarray:
    """[W·x > 0] by math.fsum of the exact float64 products (correctly rounded: exact sign)."""
    rows = range(w.shape[0]) if rows is None else rows
    w64, x64 = w.astype(np.float64), x.astype(np.float64)
    return np.array([[math.fsum((w64[r] * xb).tolist()) > 0 for r in rows] for xb in x64])


def fast(proj: DenseGaussianProjection, x: np.ndarray) -> np.ndarray:
    y = proj.signs(x)
    assert y is not None  # the compiled path applies
    return y


@pytest.mark.parametrize("n_kc", [250, 1000, 4000, 16000, 32000])
def test_codes_equal_the_exact_method_on_random_images(n_kc):
    enc = LSH(N_PN, n_kc, seed=n_kc)
    for x in (images(2, seed=n_kc), smooth_images(2, seed=n_kc)):
        got = enc(x).numpy()
        np.testing.assert_array_equal(got, old_exact(enc.projection, x))
        assert 0.4 < got.mean() < 0.6
    assert sum(enc.projection.last_counts) > 0  # some entries needed the later stages


def test_codes_equal_a_correctly_rounded_sum_and_do_not_depend_on_the_batch():
    proj = DenseGaussianProjection(N_PN, 300, seed=4)
    w = proj.weight.numpy()
    x = np.concatenate([images(5, seed=1), smooth_images(4, seed=2)])
    want = fsum_signs(w, x)
    for b in (1, 2, 3, 8):
        np.testing.assert_array_equal(fast(proj, x[:b]), want[:b])
    assert proj.signs(x) is None  # 9 inputs: more than SMALL_BATCH, the BLAS path then
    enc = LSH(N_PN, 300, seed=4)
    np.testing.assert_array_equal(enc(x).numpy(), want)           # 9 at once: exact_positive
    np.testing.assert_array_equal(enc(x[3]).numpy(), want[3])     # one 1-D view
    np.testing.assert_array_equal(enc(torch.from_numpy(x[:2])).numpy(), want[:2])
    # float input takes the float32 product and the recount: the same bits
    np.testing.assert_array_equal(enc(x[:2].astype(np.float32)).numpy(), want[:2])


def test_same_codes_under_one_and_two_blas_threads():
    enc = LSH(N_PN, 8000, seed=7)
    x = np.concatenate([images(2, seed=3), smooth_images(10, seed=4)])
    before = torch.get_num_threads()
    out = {}
    try:
        for t in (1, 2):
            torch.set_num_threads(t)
            out[t] = (enc(x[:2]).numpy(), enc(x).numpy(), old_exact(enc.projection, x))
    finally:
        torch.set_num_threads(before)
    for a, b in zip(out[1], out[2], strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(out[1][0], out[1][1][:2])  # compiled pair = BLAS batch of 12
    np.testing.assert_array_equal(out[1][1], out[1][2])


def test_same_codes_under_permuted_columns_and_row_blocks():
    """The exact product's sign does not depend on the order of its terms: W and x with their
    columns permuted, and W cut into row blocks built separately, give the same codes."""
    enc = LSH(N_PN, 4000, seed=9)
    x = np.concatenate([images(1, seed=5), smooth_images(1, seed=6)])
    want = enc(x).numpy()
    perm = np.random.default_rng(0).permutation(N_PN)
    shuffled = LSH(N_PN, 4000, seed=9)
    shuffled.projection.weight.copy_(enc.projection.weight[:, perm])  # in place: cache rebuilt
    np.testing.assert_array_equal(shuffled(x[:, perm]).numpy(), want)
    blocks = []
    for lo, hi in ((0, 1000), (1000, 1001), (1001, 4000)):
        part = DenseGaussianProjection(N_PN, hi - lo, seed=0)
        part.weight.copy_(enc.projection.weight[lo:hi])
        blocks.append(fast(part, x))
    np.testing.assert_array_equal(np.concatenate(blocks, axis=1), want)


def adversarial(proj: DenseGaussianProjection, rng: np.random.Generator) -> list[np.ndarray]:
    """Images that make the bound tight or the product 0: all 0, all 255, one bright pixel, a
    two-level image whose deviation from its mean follows a row's rounding error f_r (the
    Cauchy-Schwarz case), and the largest pixels where a row is positive."""
    w = proj.weight.numpy()
    _, q1, *_ = proj._sign_arrays()
    f_like = w / np.abs(w).max(axis=1, keepdims=True) * 127.0 - q1  # f_r up to the scale t_r
    one = np.zeros(N_PN, np.uint8)
    one[17] = 255
    return [np.zeros(N_PN, np.uint8), np.full(N_PN, 255, np.uint8), one,
            np.where(f_like[3] > 0, 255, 0).astype(np.uint8),
            np.where(f_like[5] > 0, 200, 190).astype(np.uint8),
            np.where(w[0] > 0, 255, 0).astype(np.uint8),
            rng.integers(254, 256, N_PN, dtype=np.uint8)]


def test_exact_on_adversarial_weights_and_images():
    """Rows of W made orthogonal to an input (W·x within float32 rounding of 0), rows whose
    exact product is 0, and adversarial images: the codes are the exact signs (math.fsum)."""
    rng = np.random.default_rng(11)
    proj = DenseGaussianProjection(N_PN, 400, seed=11)
    x = np.stack(adversarial(proj, rng) + [images(1, seed=12)[0]])  # 8 images
    x[:, 1], x[:, 3] = x[:, 0], x[:, 2]          # so row 41's product is exactly 0
    w = proj.weight.numpy().copy()
    for r in range(40):  # orthogonal to image r % 8 up to float32 rounding
        xb = x[r % 8].astype(np.float64)
        if xb.any():
            row = w[r].astype(np.float64)
            w[r] = (row - (row @ xb) / (xb @ xb) * xb).astype(np.float32)
    w[40] = 0.0                                   # a zero row
    w[41] = 0.0
    w[41, :4] = (1.5, -1.5, 0.25, -0.25)
    w[42] = 1e-30                                 # tiny weights: the scale t_r is large
    w[42, ::2] = -1e-30
    w[43] = np.float32(3e4)
    w[43, 100] = -3e4 * (N_PN - 1)                # one huge weight, the rest small
    w[44], w[45] = 1.0, -2.0                      # q1 = ±127 throughout: the largest int32 sums
    proj.weight.copy_(torch.from_numpy(w))
    near = (torch.from_numpy(x.astype(np.float32)) @ proj.weight.t()).abs().numpy()
    assert (near[np.arange(40) % 8, np.arange(40)][x[np.arange(40) % 8].any(1)] < 1).all()
    want = fsum_signs(w, x)
    got = fast(proj, x)
    np.testing.assert_array_equal(got, want)
    assert not got[:, 40:42].any() and not got[0].any()   # exact zeros are False
    assert got[1:, 44].all() and not got[:, 45].any()
    assert proj.last_counts[1] + proj.last_counts[2] > 0   # stage 3 or math.fsum was needed
    np.testing.assert_array_equal(old_exact(proj, x), want)


def test_the_stage_one_bound_bounds_the_exact_error():
    """For each row r and image x: |t_r·W_r·x − (A + c·Σf_r)| ≤ ‖f_r‖·‖x − c‖ + c·f1err_r, the
    exact value by rational arithmetic, on random and adversarial images; and the decomposition
    t_r·W_r = q1_r + q2_r/256 + g_r is exact, with |f_r| ≤ ½."""
    rng = np.random.default_rng(2)
    proj = DenseGaussianProjection(N_PN, 8, seed=2)
    w, q1, q2, f1sum, f1err, f1norm, f2sum, f2err, f2norm = proj._sign_arrays()
    xs = adversarial(proj, rng) + list(images(2, seed=3)) + list(smooth_images(2, seed=4))
    tight = 0.0
    for r in range(8):
        wr = [Fraction(float(v)) for v in w[r]]
        t = Fraction(127) / max(abs(v) for v in wr)          # t_r, up to its 24-bit cut
        t_r = Fraction(math.ldexp(math.floor(math.ldexp(float(t), 24 - math.frexp(float(t))[1])),
                                  math.frexp(float(t))[1] - 24))
        assert t_r <= t and t_r > t * (1 - Fraction(1, 2**23))
        f = [v * t_r - int(q) for v, q in zip(wr, q1[r], strict=True)]
        assert max(abs(v) for v in f) <= Fraction(1, 2)
        g = [v - Fraction(int(q), 256) for v, q in zip(f, q2[r], strict=True)]
        assert abs(float(sum(f)) - f1sum[r]) <= f1err[r] / 2
        assert abs(float(sum(g)) - f2sum[r]) <= f2err[r] / 2
        assert float(sum(v * v for v in f)) == pytest.approx(f1norm[r] ** 2, rel=1e-12)
        assert float(sum(v * v for v in g)) == pytest.approx(f2norm[r] ** 2, rel=1e-12)
        for x in xs:
            xi = [int(v) for v in x]
            c = (2 * sum(xi) + N_PN) // (2 * N_PN)
            dev = math.sqrt(sum((v - c) ** 2 for v in xi))
            exact = t_r * sum(v * p for v, p in zip(wr, xi, strict=True))
            a = sum(int(q) * p for q, p in zip(q1[r], xi, strict=True))
            est = a + c * f1sum[r]
            bound = (f1norm[r] * dev + c * f1err[r]) * SAFE + REL * (abs(a) + c * abs(f1sum[r]))
            err = abs(exact - Fraction(est))
            assert err <= Fraction(bound)
            a2 = a + sum(int(q) * p for q, p in zip(q2[r], xi, strict=True)) / 256
            est2 = a2 + c * f2sum[r]
            bound2 = (f2norm[r] * dev + c * f2err[r]) * SAFE + REL * (abs(a2) + c * abs(f2sum[r]))
            assert abs(exact - Fraction(est2)) <= Fraction(bound2)
            if bound > 0:
                tight = max(tight, float(err) / bound)
    assert tight > 0.5  # the two-level images push the error near the Cauchy-Schwarz bound
    assert _gamma(N_PN, 2.0 ** -53) < 1e-13


def test_the_cache_follows_w_and_is_not_pickled():
    enc = LSH(N_PN, 500, seed=1)
    x = images(2, seed=8)
    before = enc(x).numpy()
    enc.projection.weight.neg_()                            # in place: every sign flips
    flipped = enc(x).numpy()
    np.testing.assert_array_equal(flipped, fsum_signs(enc.projection.weight.numpy(), x))
    assert (flipped != before).mean() > 0.99
    enc.load_state_dict(LSH(N_PN, 500, seed=1).state_dict())  # loaded: back to the seed's W
    np.testing.assert_array_equal(enc(x).numpy(), before)
    clone = pickle.loads(pickle.dumps(enc))
    assert clone.projection._sign_cache is None
    np.testing.assert_array_equal(clone(x).numpy(), before)
    state = LSH(N_PN, 500, seed=1).projection.__getstate__()
    assert state["_sign_cache"] is None and "_sign_lock" not in state


def test_the_mb_step_uses_the_exact_codes():
    enc = LSH(N_PN, 2000, seed=3)
    mb = MushroomBody(enc, StoredMemory())
    views = smooth_images(25, seed=1)
    mb.learn(views)
    x = smooth_images(2, seed=9)
    q = old_exact(enc.projection, x)
    stored = old_exact(enc.projection, views)
    want = (q[:, None, :] != stored[None, :, :]).sum(axis=2).min(axis=1)
    np.testing.assert_array_equal(mb.novelty(x).numpy(), want.astype(np.float32))


def test_bad_input():
    proj = DenseGaussianProjection(N_PN, 10, seed=0)
    proj.weight[3, 5] = float("nan")
    with pytest.raises(ValueError, match=r"^projection\.weight='<contains NaN or inf>' is invalid: "
                                         r"must be finite values$"):
        proj.signs(images(2))
    with pytest.raises(ValueError, match=r"^exact_signs=1 is invalid: must be true or false$"):
        LSH(N_PN, 10, exact_signs=1)
    enc = LSH(N_PN, 10)
    with pytest.raises(ValueError, match=r"^x\.shape=\(2, 725\) is invalid: must be "):
        enc(images(2, n_pn=725))
    with pytest.raises(ValueError, match=r"^x\.dtype='int16' is invalid: must be "):
        enc(images(2).astype(np.int16))
    big = DenseGaussianProjection(DenseGaussianProjection.MAX_PN + 1, 1, seed=0)
    assert big.signs(np.zeros((1, big.n_pn), np.uint8)) is None  # too wide for int32 sums


@pytest.mark.slow
def test_codes_equal_the_exact_method_on_real_route_views():
    from mbnav.nav import Vision, get_route, train
    from mbnav.sim import Simulation

    vision = Vision()
    with Simulation(0) as sim:
        training = train(sim, get_route("paper"), vision)
    pairs = np.stack([training.views_left, training.views_right], axis=1)  # (25, 2, 726)
    for n_kc in (250, 8000, 32000):
        enc = LSH(N_PN, n_kc, seed=n_kc)
        stages = np.zeros(3, np.int64)
        for pair in pairs:
            np.testing.assert_array_equal(enc(pair).numpy(), old_exact(enc.projection, pair))
            stages += enc.projection.last_counts
        np.testing.assert_array_equal(enc(training.views).numpy(),
                                      old_exact(enc.projection, training.views))
        assert stages.sum() < 0.2 * pairs.shape[0] * 2 * n_kc
