"""k-winners-take-all with a deterministic tie-break.

    y_j = 1  iff  KC j is among the k largest activations a_j,

where ties at the k-th value are broken by a fixed per-KC priority (a random permutation of
0..N_KC−1 drawn once from the encoder's seed; the higher priority wins). Exactly k ones per row,
always. Ties are the normal case: integer pixels through a binary W give integer activations, and
the k-th largest value is shared by several KCs in most inputs. A ``>= threshold`` rule would give
more than k winners, and ``torch.topk`` leaves the tie order unspecified, so neither is used.

Example:
    >>> import numpy as np
    >>> # two winners among three tied 3s: priorities 2 and 1 beat 0
    >>> a = np.array([[3., 1., 3., 3., 0.]])
    >>> kwta(a, 2, np.array([0, 4, 2, 1, 3])).astype(int).tolist()
    [[0, 0, 1, 1, 0]]
"""

from __future__ import annotations

import numpy as np

from mbnav.config import fail


def tie_priority(n: int, rng: np.random.Generator) -> np.ndarray:
    """A fixed random priority per KC: a permutation of 0..n−1 (int32); higher wins ties."""
    return rng.permutation(n).astype(np.int32)


def kwta(a: np.ndarray, k: int, priority: np.ndarray, integer: bool = False) -> np.ndarray:
    """Binary (B, n) code with exactly k ones per row of the activations ``a`` (B, n).

    The k-th largest value t of each row is found with ``np.partition`` (O(n)). Every KC with
    a > t wins; the remaining k − #(a > t) places go to the KCs with a == t of highest priority.

    ``integer=True`` (the caller vouches that ``a`` holds non-negative integers, as uint8 pixels
    through a binary W give) uses one partition of the unique keys a·n + priority instead, when
    they fit in int32; the result is the same.
    """
    b, n = a.shape
    if not 1 <= k <= n:
        raise fail("k", k, f"an integer in [1, {n}]", as_typed=True)
    if integer and b and (float(a.max()) + 1.0) * n < 2**31:
        key = a.astype(np.int32, copy=False) * np.int32(n) + priority  # (B, n) distinct per row
        return key >= np.partition(key, n - k, axis=1)[:, n - k : n - k + 1]
    kth = np.partition(a, n - k, axis=1)[:, n - k : n - k + 1]  # (B, 1) the k-th largest value
    out = a > kth  # (B, n) sure winners
    tied = a == kth  # (B, n) candidates for the remaining places
    need = k - out.sum(axis=1)  # (B,) places left, >= 1
    for r in range(b):
        idx = np.flatnonzero(tied[r])
        if idx.size > need[r]:
            # keep the `need` tied KCs with the highest priority (priorities are distinct)
            idx = idx[np.argpartition(-priority[idx], need[r] - 1)[: need[r]]]
        out[r, idx] = True
    return out
