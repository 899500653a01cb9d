"""Compiled (numba) kernels of the closed-loop mushroom-body step; exact integer arithmetic.

``flyhash_codes`` fuses, for a few uint8 images, what :mod:`mbnav.models.projections` and
:mod:`mbnav.models.kwta` do in several numpy/torch passes:

1. activations a = W·x over the CSR entries of W, two images at a time: the pixels of the pair
   are packed as x₀ + 2³²·x₁ in one uint64 table, so one gather and one add serve both images
   (exact: a sum of at most N_PN pixels of 255 never reaches 2³²). The sums run as one flat
   loop over the entries, keeping the running total at the end of each row; a row's
   activation is the difference of two kept totals, so no branch waits on a row's end. W is
   read as one uint16 per entry: the PN index, bit 15 marking a row's last entry, so a pass
   moves 2 bytes per entry (N_PN ≤ 2¹⁵);
2. k-WTA by counting: a histogram of the activations gives the k-th largest value t; every KC
   with a > t wins, and the remaining places among the KCs with a = t go to the highest
   priorities (the tied priorities are sorted; ties are few). This is the order of the keys
   a·N_KC + priority that :func:`mbnav.models.kwta.kwta` selects from, so the codes are the same.

``hamming`` is the popcount of XOR of packed codes (uint64 words), as
:func:`mbnav.models.distances.hamming_packed` computes it in numpy.

``flyhash_novelty`` is the closed loop's whole MB step in one call: pixels → packed codes →
least Hamming distance to the stored packed codes. Same sums; its k-WTA (the same histogram
rule) writes the winners straight into uint64 words in
:func:`mbnav.models.distances.pack_bits`'s bit order, and the popcount and minimum follow
without leaving the kernel.

``lsh_signs`` is the sign step of LSH, H(W·x) for a dense float32 W and a few uint8 images, exact
on every machine: a product of W rounded to int8 (a quarter of W's bytes, two images per pass, in
exact integer arithmetic) with a rigorous error bound per row decides almost every sign; the rest
go to a second int8 plane of W's rounding error, then to a float64 sum of exact products (see
:meth:`mbnav.models.projections.DenseGaussianProjection.signs`).

The kernels are compiled on first use and cached on disk (``cache=True``): a fresh process
loads them in about a second instead of compiling them again.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, boundscheck=False)
def _top_k(row, k, priority, out):
    """out (bool, n) = the k largest of ``row`` (int32 >= 0), ties to the higher priority."""
    n = row.shape[0]
    m = 0
    for j in range(n):
        if row[j] > m:
            m = row[j]
    hist = np.zeros(m + 1, np.int64)
    for j in range(n):
        hist[row[j]] += 1
    t, above = m, 0
    while above + hist[t] < k:
        above += hist[t]
        t -= 1
    need, ties = k - above, hist[t]
    pmin = np.int64(-1)  # below every priority: all ties win
    if ties > need:
        tied = np.empty(ties, np.int64)
        c = 0
        for j in range(n):
            if row[j] == t:
                tied[c] = priority[j]
                c += 1
        tied.sort()
        pmin = tied[ties - need]
    for j in range(n):
        v = row[j]
        out[j] = v > t or (v == t and priority[j] >= pmin)


@njit(cache=True, nogil=True, boundscheck=False)
def flyhash_sums(x, code, nonempty, xp, last, a, out):
    """out (B, N_KC) int32 = W·x for uint8 x (B, N_PN); W as ``code`` and ``nonempty`` (see
    :func:`_pair_sums_flagged`); xp, last, a scratch as for :func:`flyhash_novelty`."""
    for b in range(0, x.shape[0], 2):
        _pair_sums_flagged(x, b, code, nonempty, xp, last, a)
        for r in range(min(2, x.shape[0] - b)):
            out[b + r] = a[r]


@njit(cache=True, nogil=True, boundscheck=False)
def flyhash_codes(x, code, nonempty, k, priority, xp, last, a, out):
    """out (B, N_KC) bool = kWTA_k(W·x) for uint8 x (B, N_PN), ties to the higher priority;
    W and scratch as for :func:`flyhash_sums`."""
    for b in range(0, x.shape[0], 2):
        _pair_sums_flagged(x, b, code, nonempty, xp, last, a)
        for r in range(min(2, x.shape[0] - b)):
            _top_k(a[r], k, priority, out[b + r])


@njit(cache=True, nogil=True, boundscheck=False)
def hamming(q, m, out):
    """out (B, M) float64 = popcount(q_b XOR m_j) for packed codes q (B, W), m (M, W) uint64."""
    for b in range(q.shape[0]):
        for j in range(m.shape[0]):
            c = 0
            for w in range(q.shape[1]):
                c += _popcount(q[b, w] ^ m[j, w])
            out[b, j] = c


@njit(cache=True, inline="always")
def _popcount(v):
    v = v - ((v >> np.uint64(1)) & np.uint64(0x5555555555555555))
    v = (v & np.uint64(0x3333333333333333)) + ((v >> np.uint64(2)) & np.uint64(0x3333333333333333))
    v = (v + (v >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return np.int64((v * np.uint64(0x0101010101010101)) >> np.uint64(56))


@njit(cache=True, nogil=True, boundscheck=False)
def _pair_sums_flagged(x, b, code, nonempty, xp, last, a):
    """a[0], a[1] = W·x[b], W·x[b + 1] from ``code`` (nnz,) uint16: the PN index of every CSR
    entry, bit 15 set on the last entry of its row. One pass reads 2 bytes per entry (no row
    ids); ``last[c]`` keeps the running total at the end of the c-th non-empty row. Returns
    the largest activation of each image."""
    two = b + 1 < x.shape[0]
    for i in range(x.shape[1]):
        v = np.uint64(x[b, i])
        if two:
            v |= np.uint64(x[b + 1, i]) << np.uint64(32)
        xp[i] = v
        xp[i + 32768] = v  # the same pixel under a flagged index: no mask in the loop below
    s = np.uint64(0)
    c = 0
    for t in range(code.shape[0]):
        v = code[t]
        s += xp[v]
        last[c] = s
        c += v >> 15
    prev = np.uint64(0)
    c = 0
    m0, m1 = 0, 0
    for j in range(nonempty.shape[0]):
        nz = nonempty[j]
        cur = last[c] if nz else prev
        c += nz
        d = cur - prev
        prev = cur
        lo, hi = np.int32(d & np.uint64(0xFFFFFFFF)), np.int32(d >> np.uint64(32))
        a[0, j] = lo
        a[1, j] = hi
        m0 = max(m0, lo)
        m1 = max(m1, hi)
    return m0, m1


@njit(cache=True, nogil=True, boundscheck=False)
def _top_k_packed(row, m, k, priority, hist, tied, mask, out):
    """out (W,) uint64 = the k largest of ``row`` (int in [0, m], histogram ``hist``), ties to
    the higher priority, packed as :func:`mbnav.models.distances.pack_bits` packs: KC i of a
    word's 64 at bit i XOR 7, padding zero. The k-WTA rule of :func:`_top_k`.

    The winners go to ``mask`` (W·64,) uint8 (0/1, its tail past n stays 0) in one compare
    pass; when the KCs tied at the threshold t outnumber the places left, a second pass
    collects them (few) and the highest priorities win. Each 8 mask bytes then become one code
    byte by one multiply: (b₀ + 2⁸b₁ + ... + 2⁵⁶b₇)·0x8040201008040201 >> 56 = Σ bᵢ·2^(7−i).
    ``tied`` (n,) int64 is scratch."""
    n = row.shape[0]
    t, above = m, 0
    while above + hist[t] < k:
        above += hist[t]
        t -= 1
    need, ties = k - above, hist[t]
    cut = t if ties > need else t - 1  # all ties win: a > t - 1
    for j in range(n):
        mask[j] = row[j] > cut
    if ties > need:
        c = 0
        for j in range(n):
            if row[j] == t:
                tied[c] = np.int64(priority[j]) * n + j  # distinct; sorts by priority
                c += 1
        part = tied[:c]
        part.sort()
        for q in range(c - need, c):
            mask[part[q] % n] = 1
    u = mask.view(np.uint64)
    magic = np.uint64(0x8040201008040201)
    for w in range(out.shape[0]):
        word = np.uint64(0)
        for b in range(8):
            word |= ((u[8 * w + b] * magic) >> np.uint64(56)) << np.uint64(8 * b)
        out[w] = word


@njit(cache=True, nogil=True, boundscheck=False)
def _histograms(a, m0, m1, hist):
    """hist[r, :m_r + 1] = the histogram of a[r] (int32 in [0, m_r]), both rows in one pass."""
    hist[0, : m0 + 1] = 0
    hist[1, : m1 + 1] = 0
    for j in range(a.shape[1]):
        hist[0, a[0, j]] += 1
        hist[1, a[1, j]] += 1


@njit(cache=True, nogil=True, boundscheck=False)
def flyhash_novelty(x, code, nonempty, k, priority, stored, xp, last, a, hist, tied, mask, packed,
                    nov):
    """For uint8 x (B, N_PN): packed (B, W) uint64 = kWTA_k(W·x) packed as ``pack_bits`` packs,
    nov (B,) float32 = min over the stored packed codes (M, W) of the Hamming distance
    (``inf`` when M = 0). W is ``code`` (see :func:`_pair_sums_flagged`) and ``nonempty``;
    xp, last, a, hist, tied, mask are scratch (see :meth:`SparseBinaryProjection.novelty`)."""
    for b in range(0, x.shape[0], 2):
        m0, m1 = _pair_sums_flagged(x, b, code, nonempty, xp, last, a)
        _histograms(a, m0, m1, hist)
        for r in range(min(2, x.shape[0] - b)):
            _top_k_packed(a[r], m0 if r == 0 else m1, k, priority, hist[r], tied, mask,
                          packed[b + r])
    for b in range(x.shape[0]):
        best = np.inf
        for j in range(stored.shape[0]):
            c = 0
            for w in range(packed.shape[1]):
                c += _popcount(packed[b, w] ^ stored[j, w])
            best = min(best, c)
        nov[b] = best


#: The integer stages' bounds are inflated by SAFE (relative) and by REL times the magnitudes of
#: the terms of an estimate: both far above the float64 rounding of the bound and of the estimate.
SAFE = 1.0 + 2.0 ** -20
REL = 2.0 ** -40


@njit(cache=True, nogil=True, boundscheck=False)
def lsh_planes(weight, q1, q2, f1sum, f1err, f1norm, f2sum, f2err, f2norm):
    """The arrays of :func:`lsh_signs` from W = ``weight`` (N_KC, N_PN) float32 (finite), one
    row at a time, all in float64:

    - t_r > 0 = 127 / max_j |W_rj| cut to a 24-bit mantissa (rounded down), so W_rj·t_r is
      exact (24 + 24 bits) and |W_rj·t_r| ≤ 127 (up to the rounding of the quotient, which
      round() absorbs); t_r = 1 for a zero row;
    - q1 = round(W_r·t_r) (half to even), f = W_r·t_r − q1, |f| ≤ ½;
    - q2 = round(256·f) clipped to ±127, g = f − q2/256.

    f and g are exact (Sterbenz: each is the difference of two floats within a factor 2 of
    each other, or one of them is 0). Σf, Σg are summed in float64, ``f1err``, ``f2err`` =
    2·γ_N·Σ|·| bound their summation error; ``f1norm``, ``f2norm`` are the 2-norms. The sign
    of W_r·x is the sign of W_r·x·t_r, which :func:`lsh_signs` bounds in these terms."""
    nkc, n = weight.shape
    gam = 2.0 * (n * 2.0 ** -53 / (1.0 - n * 2.0 ** -53))
    for r in range(nkc):
        top = 0.0
        for j in range(n):
            top = max(top, abs(np.float64(weight[r, j])))
        t = 1.0
        if top > 0.0:
            t = 127.0 / top
            e = math.frexp(t)[1]
            t = math.ldexp(math.floor(math.ldexp(t, 24 - e)), e - 24)  # 24-bit mantissa
        s1 = a1 = n1 = s2 = a2 = n2 = 0.0
        for j in range(n):
            v = np.float64(weight[r, j]) * t
            q = float(round(v))
            f = v - q
            h = 256.0 * f
            p = min(127.0, max(-127.0, float(round(h))))
            g = (h - p) / 256.0
            q1[r, j] = np.int8(q)
            q2[r, j] = np.int8(p)
            s1 += f
            a1 += abs(f)
            n1 += f * f
            s2 += g
            a2 += abs(g)
            n2 += g * g
        f1sum[r], f1err[r], f1norm[r] = s1, gam * a1, math.sqrt(n1)
        f2sum[r], f2err[r], f2norm[r] = s2, gam * a2, math.sqrt(n2)


#: Rows per block of :func:`lsh_signs`' first stage (its open entries go to stage 2 together).
LSH_BLOCK = 256


@njit(cache=True, nogil=True, boundscheck=False)
def lsh_signs(x, weight, q1, q2, f1sum, f1err, f1norm, f2sum, f2err, f2norm, out, left, counts):
    """out (B, N_KC) bool = [W·x_b > 0] exactly, for uint8 x (B, N_PN), W = ``weight`` (N_KC,
    N_PN) float32; returns the number of entries it left undecided, whose flat indices
    b·N_KC + r it wrote to ``left`` (their ``out`` is False; the caller sums them exactly).

    With the arrays of :func:`lsh_planes` (t_r·W_r = q1_r + f_r = q1_r + q2_r/256 + g_r) and an
    integer c_b (the rounded mean of x_b), exactly:

        t_r·W_r·x_b = A + c_b·Σf_r + f_r·(x_b − c_b),   A = q1_r·x_b  (an exact integer)
                    = A + q2_r·x_b/256 + c_b·Σg_r + g_r·(x_b − c_b)

    and |f_r·(x_b − c_b)| ≤ ‖f_r‖₂·‖x_b − c_b‖₂ (Cauchy–Schwarz), likewise for g_r. A sign is
    decided when the estimate (the known terms) is farther from 0 than the bound on the rest:
    the Cauchy–Schwarz term, c_b times the summation error of Σf_r (``f1err``), and a margin
    for the float64 rounding of the estimate and of the bound (SAFE, REL). Stage 1 reads q1
    once for a pair of images, a block of LSH_BLOCK rows at a time; stage 2 then reads q2_r
    for that block's open entries only; stage 3 sums the exact float64 products W_rj·x_bj of
    what is still open, decided when farther from 0 than γ_N·Σ|W_rj·x_bj|, and an entry whose
    products are all 0 is exactly 0 (False). ``counts`` (2,) int64 gets the number of entries
    that reached stage 2 and stage 3. Needs N_PN·127·255 < 2³¹ (int32 sums)."""
    nb, n = x.shape
    nkc = q1.shape[0]
    xs = np.zeros((2, n), np.int16)
    acc = np.zeros(2, np.int32)
    acc2 = np.zeros(1, np.int32)
    cs = np.zeros(2)
    dev = np.zeros(2)
    open_r = np.empty(2 * LSH_BLOCK, np.int64)
    open_i = np.empty(2 * LSH_BLOCK, np.int64)
    open_a = np.empty(2 * LSH_BLOCK)
    gam = n * 2.0 ** -53 / (1.0 - n * 2.0 ** -53)
    nleft = 0
    for b in range(0, nb, 2):
        m = min(2, nb - b)
        for i in range(2):
            if i >= m:
                xs[i, :] = 0
                continue
            tot = 0
            for j in range(n):
                tot += np.int64(x[b + i, j])
            c = (2 * tot + n) // (2 * n)  # the rounded mean, an integer
            ss = 0
            for j in range(n):
                d = np.int64(x[b + i, j]) - c
                ss += d * d
                xs[i, j] = x[b + i, j]
            cs[i] = c
            dev[i] = math.sqrt(ss)  # ss < 2**53: exact in float64, then rounded once
        for r0 in range(0, nkc, LSH_BLOCK):
            k = 0
            for r in range(r0, min(r0 + LSH_BLOCK, nkc)):
                acc[0] = 0
                acc[1] = 0
                for j in range(n):  # two plain reductions (multiply-add pairs of int16),
                    acc[0] += np.int16(q1[r, j]) * xs[0, j]  # the row read again from L1
                for j in range(n):
                    acc[1] += np.int16(q1[r, j]) * xs[1, j]
                for i in range(m):
                    c = cs[i]
                    a = float(acc[i])
                    est = a + c * f1sum[r]
                    bound = (f1norm[r] * dev[i] + c * f1err[r]) * SAFE + REL * (
                        abs(a) + c * abs(f1sum[r]))
                    out[b + i, r] = est > 0
                    if abs(est) <= bound:
                        open_r[k], open_i[k], open_a[k] = r, i, a
                        k += 1
            counts[0] += k
            for o in range(k):  # stage 2: the block's open entries, q2 rows read here only
                r, i = open_r[o], open_i[o]
                acc2[0] = 0
                for j in range(n):
                    acc2[0] += np.int16(q2[r, j]) * xs[i, j]
                c = cs[i]
                a = open_a[o] + float(acc2[0]) / 256.0
                est = a + c * f2sum[r]
                bound = (f2norm[r] * dev[i] + c * f2err[r]) * SAFE + REL * (
                    abs(a) + c * abs(f2sum[r]))
                out[b + i, r] = est > 0
                if abs(est) > bound:
                    continue
                counts[1] += 1
                s = 0.0
                sa = 0.0
                for j in range(n):
                    p = np.float64(weight[r, j]) * np.float64(x[b + i, j])  # exact
                    s += p
                    sa += abs(p)
                out[b + i, r] = s > 0
                if abs(s) <= gam * sa * SAFE:
                    out[b + i, r] = False
                    if sa > 0.0:
                        left[nleft] = (b + i) * nkc + r
                        nleft += 1
    return nleft
