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

The kernels are compiled on first use and cached on disk (``cache=True``): a fresh process
loads them in about a second instead of compiling them again.
"""

from __future__ import annotations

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
