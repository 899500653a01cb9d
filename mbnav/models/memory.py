"""Explicit visual memory: store every learned code, novelty = distance to the nearest one.

    d(y) = min_{m ∈ M} D(y, m)        (the paper's Eq. 2)

Binary codes are stored bit-packed (uint64 words) and compared by popcount of XOR; real codes
(perfect memory's pixels) are stored as float32 rows.

Example:
    >>> import torch
    >>> mem = StoredMemory()
    >>> mem.learn(torch.tensor([[True, False, True], [False, False, True]]))
    >>> mem.novelty(torch.tensor([[True, True, True]])).tolist()
    [1.0]
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from mbnav import theory
from mbnav.checks import fail
from mbnav.models._validate import as_codes
from mbnav.models.distances import (
    METRICS,
    dense_distance,
    hamming_packed,
    pack_bits,
    unpack_bits,
)
from mbnav.models.protocols import require_learned


class StoredMemory(nn.Module):
    """Stored-memory readout.

    ``metric``: "auto" (the paper's choice: Hamming for binary codes, Euclidean for pixels),
    "euclidean", "l1", "cosine" (1 − cos, see :mod:`mbnav.models.distances`) or "hamming"
    (binary codes only). Non-Hamming metrics on binary codes treat the bits as 0/1 reals.

    ``size_bits()`` counts what is stored: n_items·N_KC bits for binary codes; n_items·N_PN·8
    for real codes, since the paper counts pixels as uint8 (Table 1).
    """

    def __init__(self, metric: str = "auto"):
        super().__init__()
        if metric not in ("auto", *METRICS):
            raise fail("metric", metric, "one of auto, euclidean, l1, cosine, hamming")
        self.metric = metric
        self.reset()

    def reset(self) -> None:
        """Forget every stored item (the code width and type are forgotten too)."""
        self._chunks: list[np.ndarray] = []
        self._items: np.ndarray | None = None  # (M, words) uint64 or (M, n) float32
        self.n_learned = 0
        self.n: int | None = None
        self.binary: bool | None = None

    @property
    def resolved_metric(self) -> str | None:
        """The metric in use once the code type is known (None before the first learn)."""
        if self.binary is None or self.metric != "auto":
            return None if self.binary is None else self.metric
        return "hamming" if self.binary else "euclidean"

    def learn(self, codes) -> None:
        """Append codes (B, n) or (n,): bool, or uint8/float for pixels."""
        arr, _ = as_codes(codes, self.n, binary=self.binary)
        is_bool = arr.dtype == np.bool_
        if self.metric == "hamming" and not is_bool:
            raise fail("codes.dtype", str(arr.dtype), "bool when metric='hamming'")
        self.n, self.binary = arr.shape[1], is_bool
        self._chunks.append(pack_bits(arr) if is_bool else np.array(arr, dtype=np.float32))
        self._items = None
        self.n_learned += arr.shape[0]

    def items(self) -> np.ndarray:
        """All stored items: (M, words) uint64 packed bits, or (M, n) float32."""
        if self._items is None:
            require_learned(len(self._chunks))
            self._items = np.concatenate(self._chunks, axis=0)
            self._chunks = [self._items]
        return self._items

    def _check_query(self, codes) -> tuple[np.ndarray, bool]:
        require_learned(self.n_learned)
        return as_codes(codes, self.n, binary=self.binary)

    def _distances(self, arr: np.ndarray) -> np.ndarray:
        metric, items = self.resolved_metric, self.items()
        if metric == "hamming":
            return hamming_packed(pack_bits(arr), items)
        if self.binary:  # a real-valued metric on 0/1 codes
            return dense_distance(arr.astype(np.float64), unpack_bits(items, self.n), metric)
        return dense_distance(arr, items, metric)

    def distances(self, codes) -> np.ndarray:
        """(B, M) float64 distances from each query to each stored item."""
        arr, _ = self._check_query(codes)
        return self._distances(arr)

    def novelty(self, codes) -> torch.Tensor:
        """d = min over stored items of D(code, item): (B,) float32 (0-d for a 1-D code)."""
        arr, was_1d = self._check_query(codes)
        d = torch.from_numpy(self._distances(arr).min(axis=1).astype(np.float32))
        return d[0] if was_1d else d

    def size_bits(self) -> int:
        """Bits stored now: n_items·n (binary) or n_items·n·8 (pixels, counted as uint8)."""
        if self.n_learned == 0:
            return 0
        return self.n_learned * self.n * (1 if self.binary else 8)

    def check_encoder(self, encoder) -> None:
        """Hamming distance needs binary codes (the Readout protocol)."""
        if self.metric == "hamming" and not encoder.binary:
            raise fail("readout.metric", "hamming", "a real metric (auto, euclidean, l1, cosine) "
                       f"for the non-binary encoder {type(encoder).__name__}")

    def entropy_bound_bits(self, encoder) -> float:
        """n_items·N_KC·H(κ) for stored hashes (i.i.d. Bernoulli(κ) bits); the raw size for
        real codes (no bound claimed)."""
        if encoder.binary:
            return self.n_learned * encoder.n_out * theory.entropy(encoder.kappa)
        return float(self.size_bits())

    def extra_repr(self) -> str:
        return f"metric={self.metric!r}, n_learned={self.n_learned}"
