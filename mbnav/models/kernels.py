"""Compiled (numba) kernels of the closed-loop mushroom-body step; exact integer arithmetic.

``flyhash_codes`` fuses, for a few uint8 images, what :mod:`mbnav.models.projections` and
:mod:`mbnav.models.kwta` do in several numpy/torch passes:

1. activations a = W·x over the CSR indices of W, two images at a time: the pixels of the pair
   are packed as x₀ + 2³²·x₁ in one uint64 table, so one gather and one add serve both images
   (exact: a sum of at most N_PN pixels of 255 never reaches 2³²). The sums run as one flat
   loop over the indices, storing the running total at the row of each index; a row's
   activation is the difference of two stored totals, so no branch waits on a row's end;
2. k-WTA by counting: a histogram of the activations gives the k-th largest value t; every KC
   with a > t wins, and the remaining places among the KCs with a = t go to the highest
   priorities (the tied priorities are sorted; ties are few). This is the order of the keys
   a·N_KC + priority that :func:`mbnav.models.kwta.kwta` selects from, so the codes are the same.

``hamming`` is the popcount of XOR of packed codes (uint64 words), as
:func:`mbnav.models.distances.hamming_packed` computes it in numpy.

The kernels are compiled on first use and cached on disk (``cache=True``): a fresh process
loads them in about a second instead of compiling them again.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, boundscheck=False)
def _pair_sums(x, b, rowid, indices, fan, xp, last, a):
    """a[0], a[1] (int32) = W·x[b], W·x[b + 1] (a[1] untouched when b is the last image)."""
    two = b + 1 < x.shape[0]
    for i in range(x.shape[1]):
        v = np.uint64(x[b, i])
        if two:
            v |= np.uint64(x[b + 1, i]) << np.uint64(32)
        xp[i] = v
    s = np.uint64(0)
    for t in range(indices.shape[0]):
        s += xp[indices[t]]
        last[rowid[t]] = s
    prev = np.uint64(0)
    for j in range(fan.shape[0]):
        cur = last[j] if fan[j] else prev
        d = cur - prev
        prev = cur
        a[0, j] = np.int32(d & np.uint64(0xFFFFFFFF))
        if two:
            a[1, j] = np.int32(d >> np.uint64(32))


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
def flyhash_sums(x, rowid, indices, fan, out):
    """out (B, N_KC) int32 = W·x for uint8 x (B, N_PN); W as CSR (indices, fan) + rowid."""
    xp = np.empty(x.shape[1], np.uint64)
    last = np.empty(fan.shape[0], np.uint64)
    for b in range(0, x.shape[0], 2):
        _pair_sums(x, b, rowid, indices, fan, xp, last, out[b:b + 2])


@njit(cache=True, nogil=True, boundscheck=False)
def flyhash_codes(x, rowid, indices, fan, k, priority, out):
    """out (B, N_KC) bool = kWTA_k(W·x) for uint8 x (B, N_PN), ties to the higher priority."""
    n = fan.shape[0]
    xp = np.empty(x.shape[1], np.uint64)
    last = np.empty(n, np.uint64)
    a = np.empty((2, n), np.int32)
    for b in range(0, x.shape[0], 2):
        _pair_sums(x, b, rowid, indices, fan, xp, last, a)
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
